#define BOOST_TEST_MODULE cli.run_directory
#include <boost/test/unit_test.hpp>

#include <filesystem>
#include <fstream>
#include <set>
#include <string>
#include <vector>

#include "cli/cli_runner.hpp"
#include "scratch_path.hpp"

// A run owns its output directory: a second run into the directory of a first leaves no file of
// the first (a figure of another system beside the new trajectory.csv), also when it fails;
// files the run never writes (the user's own) stay.

using impactkit::test::runCli;
namespace fs = std::filesystem;

namespace {

fs::path scratch(const std::string& name) {
  return impactkit::test::scratchPath("rundir", name);
}

std::set<std::string> files(const fs::path& dir) {
  std::set<std::string> out;
  for (const auto& e : fs::directory_iterator(dir)) out.insert(e.path().filename().string());
  return out;
}

std::string q(const fs::path& p) {
  return "'" + p.string() + "'";
}

}  // namespace

BOOST_AUTO_TEST_CASE(a_run_without_figure_removes_the_figure_of_the_earlier_run) {
  const fs::path dir = scratch("sim");
  const auto a = runCli("observe --example beam --t-end 0.5 --quiet --out " + q(dir));
  BOOST_TEST_REQUIRE(a.exit_code == 0, a.err);
  BOOST_TEST_REQUIRE(fs::exists(dir / "figure.png"));
  BOOST_TEST_REQUIRE(fs::exists(dir / "figure.gp"));
  std::ofstream(dir / "notes.txt") << "mine\n";
  const auto b =
      runCli("simulate --example double-mass --t-end 0.5 --no-figure --quiet --out " + q(dir));
  BOOST_TEST_REQUIRE(b.exit_code == 0, b.err);
  BOOST_TEST((files(dir) ==
              std::set<std::string>{"trajectory.csv", "events.csv", "summary.json", "notes.txt"}));
  fs::remove_all(dir);
}

BOOST_AUTO_TEST_CASE(a_failed_run_leaves_no_file_of_the_earlier_run) {
  const fs::path dir = scratch("fail");
  const auto a = runCli("observe --example beam --t-end 0.5 --quiet --out " + q(dir));
  BOOST_TEST_REQUIRE(a.exit_code == 0, a.err);
  BOOST_TEST_REQUIRE(fs::exists(dir / "figure.svg"));
  // The event cap stops the double mass early: exit 3, partial output, no figure.
  const auto b =
      runCli("simulate --example double-mass --t-end 60 --max-events-per-second 5 --quiet --out " +
             q(dir));
  BOOST_TEST_REQUIRE(b.exit_code == 3, b.err);
  BOOST_TEST((files(dir) == std::set<std::string>{"trajectory.csv", "events.csv", "summary.json"}));
  std::ifstream in(dir / "summary.json");
  const std::string summary(std::istreambuf_iterator<char>(in), {});
  BOOST_TEST(summary.find("\"incomplete\"") != std::string::npos);
  BOOST_TEST(summary.find("beam") == std::string::npos);  // nothing of run A
  fs::remove_all(dir);
}

// A second run into the same directory leaves nothing of the first: (first command, what must
// exist after it, second command, the files after the second).
struct OwnedRun {
  const char* name;
  std::string first;
  int first_exit_at_most;
  fs::path made_by_first;
  std::string second;
  std::set<std::string> after_second;
};

BOOST_AUTO_TEST_CASE(certify_and_check_own_their_directories) {
  const std::vector<OwnedRun> runs{
      {"certify",
       "certify --example double-mass --samples 100 --sweep --sweep-resolution 5",
       0,
       "sweep.csv",
       "certify --example double-mass --samples 100",
       {"report.json", "report.md"}},
      // Over 2 s the observer has not synchronised yet: its check fails (exit 1), which is fine.
      {"check",
       "check --example double-mass --t-end 2 --samples 20 --only energy_identity,observer",
       1,
       fs::path("observer") / "trajectory.csv",
       "check --example double-mass --t-end 2 --samples 20 --only energy_identity",
       {"report.json", "report.md"}},
  };
  for (const auto& run : runs) {
    BOOST_TEST_CONTEXT(run.name) {
      const fs::path dir = scratch(run.name);
      const auto a = runCli(run.first + " --out " + q(dir) + " >/dev/null");
      BOOST_TEST_REQUIRE(a.exit_code <= run.first_exit_at_most, a.err);
      BOOST_TEST_REQUIRE(fs::exists(dir / run.made_by_first));
      const auto b = runCli(run.second + " --out " + q(dir) + " >/dev/null");
      BOOST_TEST_REQUIRE(b.exit_code == 0, b.err);
      BOOST_TEST((files(dir) == run.after_second));
      fs::remove_all(dir);
    }
  }
}

BOOST_AUTO_TEST_CASE(accuracy_owns_its_directory) {
  const fs::path acc = scratch("accuracy");
  const auto c = runCli(
      "accuracy --example double-mass --t-end 5 --rtols 1e-4,1e-6 --steps none "
      "--quiet --out " +
      q(acc));
  BOOST_TEST_REQUIRE(c.exit_code == 0, c.err);
  BOOST_TEST_REQUIRE(fs::exists(acc / "accuracy.png"));
  // A second study without a figure must leave no figure of the first.
  const auto d = runCli(
      "accuracy --example double-mass --t-end 5 --rtols 1e-5 --steps none "
      "--no-figure --quiet --out " +
      q(acc));
  BOOST_TEST_REQUIRE(d.exit_code == 0, d.err);
  for (const auto& f : files(acc)) {
    const bool kept = f.rfind("accuracy.", 0) != 0 || f == "accuracy.csv" || f == "accuracy.md" ||
                      f == "accuracy.dat";
    BOOST_TEST(kept, f);
  }
  BOOST_TEST(!fs::exists(acc / "accuracy.png"));
  fs::remove_all(acc);
}

BOOST_AUTO_TEST_CASE(a_new_montecarlo_study_removes_the_files_of_the_earlier_one) {
  const fs::path dir = scratch("mc");
  const std::string study =
      "montecarlo --example double-mass --trials 2 --t-end 1 --threads 1 --quiet --out " + q(dir);
  const auto a = runCli(study);
  BOOST_TEST_REQUIRE(a.exit_code == 0, a.err);
  BOOST_TEST_REQUIRE(fs::exists(dir / "envelope.png"));
  // The user removes trials.jsonl to start again: nothing of the old study may stay beside the
  // new one.
  fs::remove(dir / "trials.jsonl");
  const auto c = runCli(study + " --no-figure");
  BOOST_TEST_REQUIRE(c.exit_code == 0, c.err);
  BOOST_TEST(!fs::exists(dir / "envelope.png"));
  BOOST_TEST(fs::exists(dir / "trials.jsonl"));
  BOOST_TEST(fs::exists(dir / "study.json"));
  fs::remove_all(dir);
}
