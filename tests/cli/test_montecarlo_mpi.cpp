#define BOOST_TEST_MODULE cli.montecarlo_mpi
#include <boost/test/unit_test.hpp>
#include <nlohmann/json.hpp>

#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <thread>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <string>
#include <vector>
#include "scratch_path.hpp"
#include "text_file.hpp"

// `mpirun -n R impactkit montecarlo` (registered only with IMPACTKIT_WITH_MPI): the reference is
// the same study run by one process without mpirun. A trial depends only on (seed, index), so the
// summary's `results` must be the same text for any rank count, and trials.jsonl must hold every
// trial exactly once, written by rank 0 alone.

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

// The study: small and quick (the exact integrator, 20 s), with pairs so that both kinds of
// lines travel between ranks.
const std::string kStudy =
    "montecarlo --example double-mass --trials 16 --pairs 3 --t-end 20 --integrator exact "
    "--seed 11 --quiet";

fs::path scratch(const std::string& name) {
  return impactkit::test::scratchPath("mcmpi", name);
}

// mpirun as it works in this container: --oversubscribe (R may exceed the cores), and
// --allow-run-as-root when the tests run as root. `timeout` turns a hang into a failure.
std::string mpirun(int ranks) {
  std::string c = std::string("timeout 300 '") + IMPACTKIT_MPIEXEC + "' --oversubscribe";
  if (::geteuid() == 0) c += " --allow-run-as-root";
  return c + " -n " + std::to_string(ranks) + " ";
}

struct Run {
  int exit_code = -1;
  std::string err;
};

Run run(const std::string& prefix, const std::string& args) {
  const fs::path err =
      fs::temp_directory_path() / ("impactkit_mcmpi_err_" + std::to_string(::getpid()) + ".txt");
  const std::string command =
      prefix + "'" + IMPACTKIT_CLI + "' " + args + " >/dev/null 2>'" + err.string() + "'";
  const int status = std::system(command.c_str());
  Run r;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  std::ifstream in(err);
  std::stringstream s;
  s << in.rdbuf();
  r.err = s.str();
  fs::remove(err);
  return r;
}

json summary(const fs::path& dir) {
  std::ifstream in(dir / "summary.json");
  return json::parse(in);
}

std::vector<std::string> lines(const fs::path& file) {
  std::ifstream in(file);
  std::vector<std::string> out;
  std::string line;
  while (std::getline(in, line)) out.push_back(line);
  return out;
}

// Every trial 0..15 and pair 0..2 exactly once, each line a whole JSON object.
void checkEveryTrialOnce(const fs::path& dir) {
  std::multiset<std::pair<std::string, int>> seen;
  for (const auto& line : lines(dir / "trials.jsonl")) {
    const json j = json::parse(line);  // throws on a torn line
    seen.emplace(j["kind"].get<std::string>(), j["index"].get<int>());
  }
  BOOST_TEST(seen.size() == 19u);
  for (int i = 0; i < 16; ++i) BOOST_TEST(seen.count({"trial", i}) == 1u, "trial " << i);
  for (int p = 0; p < 3; ++p) BOOST_TEST(seen.count({"pair", p}) == 1u, "pair " << p);
}

struct Reference {
  fs::path dir = scratch("reference");
  std::string results;
  Reference() {
    const auto r = run("", kStudy + " --threads 1 --out '" + dir.string() + "'");
    BOOST_TEST_REQUIRE(r.exit_code == 0, r.err);
    results = summary(dir)["results"].dump();
  }
};

}  // namespace

BOOST_AUTO_TEST_CASE(results_do_not_depend_on_the_rank_count) {
  const Reference reference;
  BOOST_TEST(summary(reference.dir)["run"]["ranks"] == 1);
  for (const auto& [ranks, threads] : {std::pair{1, 1}, {2, 1}, {2, 2}}) {
    const fs::path dir = scratch("ranks" + std::to_string(ranks) + "_" + std::to_string(threads));
    const auto r = run(mpirun(ranks), kStudy + " --threads " + std::to_string(threads) +
                                          " --out '" + dir.string() + "'");
    BOOST_TEST_REQUIRE(r.exit_code == 0, r.err);
    const json s = summary(dir);
    BOOST_TEST(s["run"]["ranks"] == ranks);
    BOOST_TEST(s["run"]["threads"] == threads);
    BOOST_TEST(s["results"].dump() == reference.results, ranks << " ranks x " << threads);
    BOOST_TEST(s["results"]["trials"] == 16);
    BOOST_TEST(s["results"]["pairs"]["count"] == 3);
    checkEveryTrialOnce(dir);
    BOOST_TEST(fs::exists(dir / "report.md"));
    fs::remove_all(dir);
  }
  fs::remove_all(reference.dir);
}

BOOST_AUTO_TEST_CASE(resume_with_two_ranks_runs_only_the_missing_trials) {
  const Reference reference;
  // An interrupted run: the first 7 lines of the reference's trials.jsonl and a torn 8th.
  const fs::path dir = scratch("resume");
  fs::create_directories(dir);
  const auto all = lines(reference.dir / "trials.jsonl");
  BOOST_TEST_REQUIRE(all.size() == 19u);
  {
    std::ofstream out(dir / "trials.jsonl");
    for (int k = 0; k < 7; ++k) out << all[static_cast<std::size_t>(k)] << "\n";
    out << all[7].substr(0, all[7].size() / 2);
  }
  fs::copy_file(reference.dir / "study.json", dir / "study.json");  // the study's fingerprint
  const auto r = run(mpirun(2), kStudy + " --threads 1 --resume --out '" + dir.string() + "'");
  BOOST_TEST_REQUIRE(r.exit_code == 0, r.err);
  const json s = summary(dir);
  BOOST_TEST(s["results"].dump() == reference.results);
  BOOST_TEST(s["run"]["ranks"] == 2);
  // The torn line was cut from the file, not continued by the next line appended.
  checkEveryTrialOnce(dir);
  BOOST_TEST(lines(dir / "trials.jsonl")[6] == all[6]);
  fs::remove_all(dir);
  fs::remove_all(reference.dir);
}

BOOST_AUTO_TEST_CASE(a_bad_out_directory_fails_on_every_rank_without_hanging) {
  // trials.jsonl exists and --resume is not given: rank 0 finds it, and the error must reach
  // rank 1 too (it would wait in the broadcast forever otherwise; `timeout` would say 124).
  const fs::path dir = scratch("exists");
  fs::create_directories(dir);
  { std::ofstream(dir / "trials.jsonl") << ""; }
  const auto r = run(mpirun(2), kStudy + " --out '" + dir.string() + "'");
  BOOST_TEST(r.exit_code == 2, r.err);
  BOOST_TEST(r.err.find("use --resume") != std::string::npos, r.err);
  BOOST_TEST(fs::file_size(dir / "trials.jsonl") == 0u);
  BOOST_TEST(!fs::exists(dir / "summary.json"));
  fs::remove_all(dir);
}

BOOST_AUTO_TEST_CASE(an_interrupted_two_rank_run_keeps_whole_lines_and_resumes) {
  // Long enough (200 s trials) that mpirun is still running when the first lines appear.
  const std::string study =
      "montecarlo --example double-mass --trials 120 --t-end 200 --integrator exact --seed 5 "
      "--threads 1 --quiet --out ";
  const fs::path reference = scratch("kill_reference"), dir = scratch("kill");
  const auto ref = run("", study + "'" + reference.string() + "'");
  BOOST_TEST_REQUIRE(ref.exit_code == 0, ref.err);
  // mpirun itself receives the SIGINT (as from Ctrl-C) and forwards it to the ranks.
  const std::string command = "exec " + mpirun(2) + "'" + IMPACTKIT_CLI + "' " + study + "'" +
                              dir.string() + "' >/dev/null 2>&1";
  pid_t pid = 0;
  char sh[] = "/bin/sh", c[] = "-c";
  std::vector<char> text(command.begin(), command.end());
  text.push_back('\0');
  char* argv[] = {sh, c, text.data(), nullptr};
  BOOST_TEST_REQUIRE(::posix_spawn(&pid, "/bin/sh", nullptr, nullptr, argv, environ) == 0);
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
  while (lines(dir / "trials.jsonl").size() < 3 && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  ::kill(pid, SIGINT);
  int status = 0;
  ::waitpid(pid, &status, 0);
  // mpirun has exited; make sure no rank of the interrupted run is still writing before the
  // resume reads the file (pgrep exits 1 once no process names the directory).
  for (int k = 0; k < 300; ++k) {
    const std::string probe = "pgrep -f '" + dir.string() + "' >/dev/null";
    if (std::system(probe.c_str()) != 0) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  const auto written = lines(dir / "trials.jsonl");
  BOOST_TEST(written.size() >= 3u);
  BOOST_TEST_MESSAGE("interrupted after " << written.size() << " of 120 lines");
  for (const auto& line : written) BOOST_TEST(json::accept(line), line);
  std::set<int> written_indices;
  for (const auto& line : written)
    if (json::accept(line)) written_indices.insert(json::parse(line)["index"].get<int>());
  BOOST_TEST(written_indices.size() == written.size());  // no trial twice
  const auto r = run(mpirun(2), study + "'" + dir.string() + "' --resume");
  BOOST_TEST_REQUIRE(r.exit_code == 0, r.err);
  BOOST_TEST(summary(dir)["results"].dump() == summary(reference)["results"].dump());
  std::set<int> seen;
  for (const auto& line : lines(dir / "trials.jsonl"))
    seen.insert(json::parse(line)["index"].get<int>());
  BOOST_TEST(seen.size() == 120u);
  BOOST_TEST(lines(dir / "trials.jsonl").size() == 120u);
  fs::remove_all(dir);
  fs::remove_all(reference);
}

// The other studies over the same plugin (analysis/study_runner.hpp): for each, the reference is
// one process without mpirun, and 1 rank, 2 ranks x 1 thread and 2 ranks x 2 threads must give
// the same results: robustness's summary `results` and its trials.jsonl lines (sorted: they
// arrive in any order, and carry no time), and the ordered rewrite of a complete bifurcation
// diagram (samples.csv, values.jsonl) and basin grid (cells.csv), byte for byte.
namespace {

using impactkit::test::readText;

std::vector<std::string> sortedLines(const fs::path& file) {
  auto l = lines(file);
  std::sort(l.begin(), l.end());
  return l;
}

// Runs `study` without mpirun and with each rank x thread count, and hands each directory to
// `same(reference, dir)`.
template <class Same>
void compareOverRanks(const std::string& name, const std::string& study, Same same) {
  const fs::path reference = scratch(name + "_reference");
  const auto ref = run("", study + " --threads 1 --out '" + reference.string() + "'");
  BOOST_TEST_REQUIRE(ref.exit_code == 0, ref.err);
  for (const auto& [ranks, threads] : {std::pair{1, 1}, {2, 1}, {2, 2}}) {
    const fs::path dir =
        scratch(name + "_ranks" + std::to_string(ranks) + "_" + std::to_string(threads));
    const auto r = run(mpirun(ranks), study + " --threads " + std::to_string(threads) + " --out '" +
                                          dir.string() + "'");
    BOOST_TEST_REQUIRE(r.exit_code == 0, r.err);
    BOOST_TEST_INFO(name << ": " << ranks << " ranks x " << threads << " threads");
    same(reference, dir);
    fs::remove_all(dir);
  }
  fs::remove_all(reference);
}

}  // namespace

BOOST_AUTO_TEST_CASE(robustness_results_do_not_depend_on_the_rank_count) {
  compareOverRanks(
      "robustness",
      "robustness --example double-mass --t-end 20 --trials 3 --jitter 0,1e-4 --miss 0.2 "
      "--integrator exact --quiet --no-figure",
      [](const fs::path& reference, const fs::path& dir) {
        BOOST_TEST(summary(dir)["results"].dump() == summary(reference)["results"].dump());
        const auto a = sortedLines(reference / "trials.jsonl"),
                   b = sortedLines(dir / "trials.jsonl");
        BOOST_TEST(a.size() == 18u);  // (2 jitter levels + 1 miss level) x 2 gates x 3 trials
        BOOST_TEST((a == b));
      });
}

BOOST_AUTO_TEST_CASE(bifurcation_diagrams_do_not_depend_on_the_rank_count) {
  compareOverRanks(
      "bifurcation",
      "bifurcation --example impact-oscillator --parameter omega --from 2.4 --to 2.7 --values 12 "
      "--direction both --blocks 3 --transient-periods 40 --sample-periods 8 --quiet "
      "--no-figure",
      [](const fs::path& reference, const fs::path& dir) {
        BOOST_TEST(summary(dir)["status"] == "complete");
        BOOST_TEST(summary(dir)["values_done"] == 24);
        BOOST_TEST(readText(dir / "values.jsonl") == readText(reference / "values.jsonl"));
        BOOST_TEST(readText(dir / "samples.csv") == readText(reference / "samples.csv"));
        BOOST_TEST(summary(dir)["distinct_points"].dump() ==
                   summary(reference)["distinct_points"].dump());
      });
}

BOOST_AUTO_TEST_CASE(basin_grids_do_not_depend_on_the_rank_count) {
  compareOverRanks(
      "basins",
      "basins --example impact-oscillator --resolution 5,4 --transient-periods 40 "
      "--quiet --no-figure",
      [](const fs::path& reference, const fs::path& dir) {
        BOOST_TEST(summary(dir)["status"] == "complete");
        BOOST_TEST(readText(dir / "cells.csv") == readText(reference / "cells.csv"));
        BOOST_TEST(summary(dir)["attractors"].dump() == summary(reference)["attractors"].dump());
      });
}

BOOST_AUTO_TEST_CASE(a_bifurcation_resumed_with_two_ranks_equals_the_uninterrupted_one) {
  // values.jsonl cut inside a line after a third of it, samples.csv after half: the chains go
  // on from the states of their finished values on every rank (the root broadcasts them).
  const std::string study =
      "bifurcation --example impact-oscillator --parameter omega --from 2.4 --to 2.7 --values 12 "
      "--direction both --blocks 3 --transient-periods 40 --sample-periods 8 --quiet "
      "--no-figure --threads 1";
  const fs::path reference = scratch("bif_resume_reference"), dir = scratch("bif_resume");
  const auto ref = run("", study + " --out '" + reference.string() + "'");
  BOOST_TEST_REQUIRE(ref.exit_code == 0, ref.err);
  fs::create_directories(dir);
  const std::string values = readText(reference / "values.jsonl"),
                    samples = readText(reference / "samples.csv");
  std::ofstream(dir / "values.jsonl")
      << values.substr(0, values.find('\n', values.size() / 3) + 25);
  std::ofstream(dir / "samples.csv") << samples.substr(0, samples.size() / 2 + 7);
  fs::copy_file(reference / "study.json", dir / "study.json");
  const auto r = run(mpirun(2), study + " --resume --out '" + dir.string() + "'");
  BOOST_TEST_REQUIRE(r.exit_code == 0, r.err);
  BOOST_TEST(readText(dir / "values.jsonl") == values);
  BOOST_TEST(readText(dir / "samples.csv") == samples);
  fs::remove_all(dir);
  fs::remove_all(reference);
}
