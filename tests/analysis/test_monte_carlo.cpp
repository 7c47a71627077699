#define BOOST_TEST_MODULE analysis.monte_carlo
#include <boost/test/unit_test.hpp>
#include <nlohmann/json.hpp>

#include <signal.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <thread>

#include "cli/cli_runner.hpp"
#include "impactkit/analysis/monte_carlo.hpp"
#include "impactkit/core/examples/examples.hpp"

using namespace impactkit;
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

fs::path scratch(const std::string& name) {
  const fs::path p =
      fs::temp_directory_path() / ("impactkit_mc_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(p);
  return p;
}

json readResults(const fs::path& dir) {
  std::ifstream in(dir / "summary.json");
  return json::parse(in)["results"];
}

// The double-mass example with a hundred times the damping (slowest decay rate of M^-1 C about 0.38
// /s): slaves synchronise within tens of seconds.
core::SystemDescription wellDamped() {
  core::DoubleMassParameters p;
  p.c1 = p.c2 = 2.0;
  return core::doubleMassExample(p);
}

analysis::MonteCarloOptions baseOptions(const fs::path& out) {
  analysis::MonteCarloOptions o;
  o.trials = 6;
  o.t_end = 20.0;
  o.seed = 42;
  o.box.assign(4, {-0.5, 0.5});
  o.out = out;
  return o;
}

int lines(const fs::path& file) {
  std::ifstream in(file);
  int n = 0;
  std::string line;
  while (std::getline(in, line)) n += !line.empty();
  return n;
}

}  // namespace

BOOST_AUTO_TEST_CASE(results_identical_for_one_and_two_threads) {
  const auto a = scratch("t1"), b = scratch("t2");
  auto o = baseOptions(a);
  o.threads = 1;
  o.pairs = 1;
  (void)analysis::runMonteCarlo(wellDamped(), o);
  o.out = b;
  o.threads = 2;
  (void)analysis::runMonteCarlo(wellDamped(), o);
  BOOST_TEST(readResults(a).dump() == readResults(b).dump());
  BOOST_TEST(readResults(a)["trials"] == 6);
  fs::remove_all(a);
  fs::remove_all(b);
}

BOOST_AUTO_TEST_CASE(resume_after_a_torn_file_equals_an_uninterrupted_run) {
  const auto full = scratch("full"), part = scratch("part");
  auto o = baseOptions(full);
  (void)analysis::runMonteCarlo(wellDamped(), o);
  // Keep the first 3 lines and a torn fourth, as a kill in mid-write could leave.
  fs::create_directories(part);
  {
    std::ifstream in(full / "trials.jsonl");
    std::ofstream out(part / "trials.jsonl");
    std::string line;
    for (int k = 0; k < 3 && std::getline(in, line); ++k) out << line << "\n";
    std::getline(in, line);
    out << line.substr(0, line.size() / 2);
  }
  fs::copy_file(full / "study.json", part / "study.json");  // the study's fingerprint
  o.out = part;
  BOOST_CHECK_THROW((void)analysis::runMonteCarlo(wellDamped(), o),
                    std::invalid_argument);  // exists, no --resume
  o.resume = true;
  const auto outcome = analysis::runMonteCarlo(wellDamped(), o);
  BOOST_TEST(outcome.complete);
  BOOST_TEST(readResults(part).dump() == readResults(full).dump());
  fs::remove_all(full);
  fs::remove_all(part);
}

BOOST_AUTO_TEST_CASE(resume_completes_a_whole_last_line_and_refuses_a_bad_middle_one) {
  // The study runner's resume (analysis/study_runner.hpp): a whole last line without its
  // newline (a kill just before the newline) is kept and completed, so the next line appended
  // starts a line of its own; a line that is not JSON before the last one is an error naming the
  // file and the line, and the file is left as it was.
  const auto full = scratch("whole_full"), part = scratch("whole_part");
  auto o = baseOptions(full);
  (void)analysis::runMonteCarlo(wellDamped(), o);
  std::vector<std::string> all;
  {
    std::ifstream in(full / "trials.jsonl");
    for (std::string line; std::getline(in, line);) all.push_back(line);
  }
  BOOST_REQUIRE(all.size() >= 3u);
  fs::create_directories(part);
  fs::copy_file(full / "study.json", part / "study.json");
  {
    std::ofstream out(part / "trials.jsonl");
    out << all[0] << "\n" << all[1];  // no newline after the second line
  }
  o.out = part;
  o.resume = true;
  BOOST_TEST(analysis::runMonteCarlo(wellDamped(), o).complete);
  BOOST_TEST(readResults(part).dump() == readResults(full).dump());
  std::size_t lines = 0;
  {
    std::ifstream in(part / "trials.jsonl");
    for (std::string line; std::getline(in, line); ++lines)
      BOOST_TEST(nlohmann::json::accept(line), line);
  }
  BOOST_TEST(lines == all.size());
  const std::string bad = all[0] + "\nnot json\n" + all[2] + "\n";
  {
    std::ofstream out(part / "trials.jsonl", std::ios::trunc);
    out << bad;
  }
  try {
    (void)analysis::runMonteCarlo(wellDamped(), o);
    BOOST_FAIL("no throw");
  } catch (const laws::InputError& e) {
    BOOST_TEST(e.field() == "monte_carlo.resume");
    BOOST_TEST(e.message().find("trials.jsonl:2: not a JSON line") != std::string::npos,
               e.message());
  }
  std::ifstream in(part / "trials.jsonl");
  std::stringstream now;
  now << in.rdbuf();
  BOOST_TEST(now.str() == bad);
  fs::remove_all(full);
  fs::remove_all(part);
}

BOOST_AUTO_TEST_CASE(well_damped_slaves_synchronise_and_v_never_increases) {
  const auto dir = scratch("sync");
  auto o = baseOptions(dir);
  o.t_end = 60.0;
  o.pairs = 2;
  const auto outcome = analysis::runMonteCarlo(wellDamped(), o);
  const auto r = readResults(dir);
  BOOST_TEST(outcome.fraction_synchronized == 1.0);
  BOOST_TEST(r["worst_max_V_increase"].get<double>() <=
             1e-9);                             // Theorem 1, up to integration error
  BOOST_TEST(r["pairs"]["synchronized"] == 2);  // any two slave solutions converge
  BOOST_TEST(r["rate_quantiles"]["0.5"].get<double>() > 0.0);
  fs::remove_all(dir);
}

BOOST_AUTO_TEST_CASE(chi_breaking_assumption_a1_stalls_v) {
  // Negative control: contact 0 held closed for ever from t = 5 s. The slave's contact 0 then
  // acts as a one-way clutch that never opens, the error keeps an offset (eq. 40) and V stalls,
  // while the same slaves converge under the master's true chi.
  const auto good = scratch("good"), held = scratch("held");
  auto o = baseOptions(good);
  o.t_end = 60.0;
  o.trials = 4;
  (void)analysis::runMonteCarlo(wellDamped(), o);
  o.out = held;
  o.control = analysis::NegativeControl::HoldClosed;
  o.hold_contact = 0;
  o.hold_from = 5.0;
  (void)analysis::runMonteCarlo(wellDamped(), o);
  BOOST_TEST(readResults(good)["fraction_synchronized"].get<double>() == 1.0);
  {  // the master does impact, so the slaves see a non-trivial chi
    std::ifstream trials(good / "trials.jsonl");
    std::string line;
    std::getline(trials, line);
    BOOST_TEST(json::parse(line)["impacts"].get<long>() > 0);
  }
  BOOST_TEST(readResults(held)["fraction_synchronized"].get<double>() < 1.0);
  std::ifstream in(held / "report.md");
  std::stringstream text;
  text << in.rdbuf();
  BOOST_TEST(text.str().find("Assumption A1") != std::string::npos);
  fs::remove_all(good);
  fs::remove_all(held);
}

BOOST_AUTO_TEST_CASE(wilson_interval_against_hand_values) {
  // k = 0: [0, z^2 / (n + z^2)]; k = 5 of 10: symmetric about 1/2 (tabulated 0.2366, 0.7634).
  const auto [lo0, hi0] = analysis::wilsonInterval(0, 4);
  BOOST_TEST(lo0 == 0.0);
  BOOST_TEST(hi0 == 1.96 * 1.96 / (4 + 1.96 * 1.96), boost::test_tools::tolerance(1e-12));
  const auto [lo, hi] = analysis::wilsonInterval(5, 10);
  BOOST_TEST(std::abs(lo - 0.2366) < 1e-4);
  BOOST_TEST(std::abs(hi - 0.7634) < 1e-4);
}

BOOST_AUTO_TEST_CASE(streams_depend_on_seed_and_index_only) {
  BOOST_TEST(analysis::streamSeed(1, 2, 3) == analysis::streamSeed(1, 2, 3));
  BOOST_TEST(analysis::streamSeed(1, 2, 3) != analysis::streamSeed(1, 2, 4));
  BOOST_TEST(analysis::streamSeed(1, 2, 3) != analysis::streamSeed(2, 2, 3));
  BOOST_TEST(analysis::streamSeed(1, 2, 3) != analysis::streamSeed(1, 3, 3));
}

namespace {

// SIGTERM a CLI study after a few finished trials; --resume completes it to the same results as
// an uninterrupted run. `args` ends with --out; `trials` is its --trials.
void killAndResume(const std::string& name, const std::string& args, int trials) {
  const auto dir = scratch("kill" + name), ref = scratch("ref" + name);
  const std::string pidfile = (dir.string() + ".pid");
  const std::string cmd = std::string("'") + IMPACTKIT_CLI + "' " + args + "'" + dir.string() +
                          "' >/dev/null 2>&1 & echo $! > '" + pidfile + "'";
  BOOST_REQUIRE(std::system(cmd.c_str()) == 0);
  // Wait for a few finished trials, then SIGTERM.
  for (int k = 0; k < 600 && lines(dir / "trials.jsonl") < 3; ++k)
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  std::ifstream pid_in(pidfile);
  int pid = 0;
  pid_in >> pid;
  BOOST_REQUIRE(pid > 0);
  ::kill(pid, SIGTERM);
  for (int k = 0; k < 600 && ::kill(pid, 0) == 0; ++k)
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  const int kept = lines(dir / "trials.jsonl");
  BOOST_TEST(kept >= 3);
  BOOST_TEST(kept < trials, "the run was interrupted");
  {
    std::ifstream in(dir / "trials.jsonl");
    std::string line;
    while (std::getline(in, line)) BOOST_CHECK(json::accept(line));  // whole lines only
  }
  const auto resumed = impactkit::test::runCli(args + "'" + dir.string() + "' --resume");
  BOOST_TEST(resumed.exit_code == 0, resumed.err);
  const auto full = impactkit::test::runCli(args + "'" + ref.string() + "'");
  BOOST_TEST(full.exit_code == 0, full.err);
  BOOST_TEST(readResults(dir).dump() == readResults(ref).dump());
  fs::remove_all(dir);
  fs::remove_all(ref);
  fs::remove(pidfile);
}

}  // namespace

BOOST_AUTO_TEST_CASE(killed_cli_run_keeps_whole_lines_and_resumes) {
  killAndResume("per",
                "montecarlo --example double-mass --trials 30 --t-end 40 --threads 1 --seed 5 "
                "--quiet --integrator cvode --out ",  // per trial
                30);
}

BOOST_AUTO_TEST_CASE(killed_ensemble_run_keeps_whole_lines_and_resumes) {
  // The ensemble path writes its blocks' lines one by one: a kill keeps whole lines of finished
  // blocks, and the resumed study (other blocks) has the same results.
  killAndResume("ens",
                "montecarlo --example double-mass --trials 4000 --t-end 40 --threads 2 --seed 5 "
                "--quiet --no-figure --out ",
                4000);
}

BOOST_AUTO_TEST_CASE(bad_options_are_rejected_with_the_option_named) {
  auto o = baseOptions(scratch("bad"));
  o.box.assign(3, {-1.0, 1.0});
  try {
    (void)analysis::runMonteCarlo(wellDamped(), o);
    BOOST_ERROR("expected an error");
  } catch (const impactkit::laws::InputError& e) {
    BOOST_TEST(e.field() == "monte_carlo.box");  // the options' path; the CLI names its flag
  }
  BOOST_CHECK_THROW((void)analysis::parseParameterRange("restitution=0.2:1.5", 2),
                    std::invalid_argument);
  BOOST_CHECK_THROW((void)analysis::parseParameterRange("mass=1:2", 2), std::invalid_argument);
  BOOST_CHECK_THROW((void)analysis::parseParameterRange("master.q0.2=1:2", 2),
                    std::invalid_argument);
  const auto p = analysis::parseParameterRange("master.u0.1=-1:1", 2);
  BOOST_TEST(p.key == "master.u0.1");
  BOOST_TEST(p.lo == -1.0);
}

BOOST_AUTO_TEST_CASE(exact_integrator_study_keeps_v_non_increasing_and_agrees_with_cvode) {
  // Theorem 1 on the paper's double mass, slaves from a box around the example's slave, every
  // slave replaying the master's log (slave-only runs stop at each logged instant). A stop-time
  // bug of the exact integrator once returned the state at the next logged event for the grid
  // samples before it: V jumped to 5 V0 while CVODE's V decreased. Here both integrators must
  // keep V non-increasing, and agree on V at t = 10 and 20 (well inside the master's horizon of
  // predictability, ~48 s at the default rtol).
  std::map<std::string, json> lines_by_integrator;
  for (const auto kind : {core::IntegratorKind::Exact, core::IntegratorKind::Cvode}) {
    const auto dir = scratch(core::toString(kind));
    auto o = baseOptions(dir);
    o.trials = 4;
    o.t_end = 30.0;
    o.box.assign(4, {-1.0, 1.0});
    o.simulation.integrator.kind = kind;
    o.path = analysis::MonteCarloPath::PerTrial;  // the per-trial integrators themselves
    const auto outcome = analysis::runMonteCarlo(core::doubleMassExample(), o);
    BOOST_TEST(outcome.trials_done == 4);
    const auto r = readResults(dir);
    BOOST_TEST(r["trials_ok"] == 4);
    BOOST_TEST(r["worst_max_V_increase"].get<double>() <= 1e-9, core::toString(kind));
    std::ifstream in(dir / "trials.jsonl");
    std::string line;
    json by_index = json::object();
    while (std::getline(in, line)) {
      const json j = json::parse(line);
      by_index[std::to_string(j["index"].get<int>())] = j["V_at"];
    }
    lines_by_integrator[core::toString(kind)] = by_index;
    fs::remove_all(dir);
  }
  for (int i = 0; i < 4; ++i) {
    for (const char* t : {"10", "20"}) {
      const double a = lines_by_integrator["exact"][std::to_string(i)][t];
      const double b = lines_by_integrator["cvode"][std::to_string(i)][t];
      BOOST_TEST(std::abs(a - b) <= 1e-6 * std::abs(b), "trial " << i << " V(" << t << ")");
    }
  }
}

BOOST_AUTO_TEST_CASE(an_overflowing_v0_fails_the_trial_instead_of_synchronising) {
  // V0 = Inf once counted as synchronised (Inf <= tol * Inf).
  const auto dir = scratch("overflow");
  auto o = baseOptions(dir);
  o.trials = 3;
  o.t_end = 1.0;
  o.box = {{-1e200, 1e200}, {-1.0, 1.0}, {-1.0, 1.0}, {-1.0, 1.0}};
  o.simulation.integrator.kind = core::IntegratorKind::Exact;
  const auto outcome = analysis::runMonteCarlo(core::doubleMassExample(), o);
  const auto r = readResults(dir);
  BOOST_TEST(outcome.trials_failed == 3);
  BOOST_TEST(r["fraction_synchronized"].get<double>() == 0.0);
  BOOST_TEST(r["first_errors"][0]["message"].get<std::string>().find("not finite at t = 0") !=
             std::string::npos);
  fs::remove_all(dir);
}

namespace {

std::map<int, json> trialLines(const fs::path& dir) {
  std::ifstream in(dir / "trials.jsonl");
  std::string line;
  std::map<int, json> by_index;
  while (std::getline(in, line)) {
    json j = json::parse(line);
    if (j["kind"] != "trial") continue;
    j.erase("wall_time_s");
    const int index = j["index"].get<int>();
    by_index[index] = std::move(j);
  }
  return by_index;
}

bool close(double a, double b, double v0) {
  return std::abs(a - b) <= 1e-10 * std::abs(b) + 1e-14 * v0;
}

}  // namespace

BOOST_AUTO_TEST_CASE(ensemble_path_agrees_with_the_per_trial_exact_path) {
  // The paper's double mass (no slave synchronises in 30 s) and its well-damped variant (all
  // do in 60 s), 12 trials, both paths with the exact integrator: the same x0 (same streams), V
  // at the same grid instants within 1e-10 relative + 1e-14 V0, the same impacts; sync_time
  // equal (the grid definition on both paths; it could differ by one grid step only where the
  // exact crossing lies within rounding of a grid point, which none of these does).
  for (const bool damped : {false, true}) {
    std::map<std::string, std::map<int, json>> by_path;
    for (const auto path :
         {analysis::MonteCarloPath::Ensemble, analysis::MonteCarloPath::PerTrial}) {
      const std::string name = path == analysis::MonteCarloPath::Ensemble ? "ens" : "per";
      const auto dir = scratch("path_" + name);
      auto o = baseOptions(dir);
      o.trials = 12;
      o.t_end = damped ? 60.0 : 30.0;
      o.box.assign(4, {-1.0, 1.0});
      o.simulation.integrator.kind = core::IntegratorKind::Exact;
      o.path = path;
      o.threads = 2;
      (void)analysis::runMonteCarlo(damped ? wellDamped() : core::doubleMassExample(), o);
      std::ifstream in(dir / "summary.json");
      BOOST_TEST(json::parse(in)["run"]["path"] ==
                 (path == analysis::MonteCarloPath::Ensemble ? "ensemble" : "per_trial"));
      by_path[name] = trialLines(dir);
      fs::remove_all(dir);
    }
    const auto& e = by_path["ens"];
    const auto& p = by_path["per"];
    BOOST_TEST(e.size() == 12u);
    BOOST_TEST(p.size() == 12u);
    for (const auto& [i, a] : e) {
      const json& b = p.at(i);
      BOOST_TEST(a["status"] == "ok");
      BOOST_TEST(b["status"] == "ok");
      // Every field of the per-trial line is there.
      for (const auto& item : b.items())
        BOOST_TEST(a.contains(item.key()), "trial " << i << " " << item.key());
      BOOST_TEST(a["slave_q0"] == b["slave_q0"]);
      BOOST_TEST(a["slave_u0"] == b["slave_u0"]);
      const double v0 = b["V0"];
      BOOST_TEST(close(a["V0"], b["V0"], v0), "trial " << i);
      BOOST_TEST(close(a["V_end"], b["V_end"], v0), "trial " << i);
      for (const auto& [t, v] : b["V_at"].items())
        BOOST_TEST(close(a["V_at"][t], v, v0), "trial " << i << " V(" << t << ")");
      BOOST_TEST(a["V_envelope"].size() == b["V_envelope"].size());
      for (std::size_t k = 0; k < b["V_envelope"].size(); ++k)
        BOOST_TEST(std::abs(a["V_envelope"][k].get<double>() - b["V_envelope"][k].get<double>()) <=
                       1e-10 * std::abs(b["V_envelope"][k].get<double>()) + 1e-14,
                   "trial " << i << " envelope " << k);
      BOOST_TEST(a["sync_time"] == b["sync_time"], "trial " << i);
      BOOST_TEST(a["impacts"] == b["impacts"], "trial " << i);
      BOOST_TEST(a["inadmissible_impacts"] == b["inadmissible_impacts"]);
      BOOST_TEST(a["max_V_increase_relative"].get<double>() <= 1e-9);
      // rate: the same rule over the ensemble's requested instants, not every grid instant.
      BOOST_TEST(a["rate"].is_null() == b["rate"].is_null());
      if (!b["rate"].is_null())
        BOOST_TEST(std::abs(a["rate"].get<double>() - b["rate"].get<double>()) <=
                       0.1 * std::abs(b["rate"].get<double>()),
                   "trial " << i);
      if (damped) BOOST_TEST(!b["sync_time"].is_null());
    }
  }
}

BOOST_AUTO_TEST_CASE(ensemble_path_identical_for_one_and_two_threads) {
  std::map<int, std::map<int, json>> by_threads;
  for (const int threads : {1, 2}) {
    const auto dir = scratch("ens_threads" + std::to_string(threads));
    auto o = baseOptions(dir);
    o.trials = 12;
    o.t_end = 30.0;
    o.threads = threads;
    o.pairs = 1;
    o.path = analysis::MonteCarloPath::Ensemble;
    (void)analysis::runMonteCarlo(core::doubleMassExample(), o);
    by_threads[threads] = trialLines(dir);
    fs::remove_all(dir);
  }
  BOOST_TEST(by_threads[1].size() == 12u);
  for (const auto& [i, a] : by_threads[1]) BOOST_TEST(a.dump() == by_threads[2].at(i).dump());
}

BOOST_AUTO_TEST_CASE(ensemble_path_runs_the_negative_controls) {
  for (const auto control :
       {analysis::NegativeControl::NewtonSlave, analysis::NegativeControl::HoldClosed}) {
    std::map<std::string, std::map<int, json>> by_path;
    for (const auto path :
         {analysis::MonteCarloPath::Ensemble, analysis::MonteCarloPath::PerTrial}) {
      const std::string name = path == analysis::MonteCarloPath::Ensemble ? "ens" : "per";
      const auto dir = scratch("ctl_" + name);
      auto o = baseOptions(dir);
      o.trials = 4;
      o.t_end = 30.0;
      o.simulation.integrator.kind = core::IntegratorKind::Exact;
      o.control = control;
      o.hold_contact = 0;
      o.hold_from = 5.0;
      o.path = path;
      (void)analysis::runMonteCarlo(core::doubleMassExample(), o);
      by_path[name] = trialLines(dir);
      fs::remove_all(dir);
    }
    for (const auto& [i, a] : by_path["ens"]) {
      const json& b = by_path["per"].at(i);
      BOOST_TEST(a["status"] == b["status"], "trial " << i << " " << a.value("message", ""));
      if (b["status"] != "ok") continue;
      const double v0 = b["V0"];
      BOOST_TEST(close(a["V_end"], b["V_end"], v0), "trial " << i);
      BOOST_TEST(a["impacts"] == b["impacts"]);
      BOOST_TEST(a["inadmissible_impacts"] == b["inadmissible_impacts"]);
    }
  }
}
