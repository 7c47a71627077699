// Run-to-run determinism of the real CLI: the same inputs and seed give byte-identical outputs.
// simulate/observe: trajectory.csv, events.csv, and summary.json without its wall-clock fields;
// certify and check: report.json. (Monte-Carlo results for 1 vs 2 threads are compared in
// tests/analysis/test_monte_carlo.cpp, results_identical_for_one_and_two_threads.)

#define BOOST_TEST_MODULE cli.determinism
#include <boost/test/unit_test.hpp>

#include <filesystem>
#include <string>

#include "cli/cli_runner.hpp"
#include "cli/output_checks.hpp"

namespace fs = std::filesystem;
using namespace impactkit::test;

namespace {

/// Runs `impactkit <args> --out <dir>/<name>` and requires exit 0 (or 1, a failed check, where
/// `check_may_fail`: `check` reports a claim that does not hold on a short run with exit 1).
fs::path runInto(const std::string& args, const fs::path& dir, const std::string& name,
                 bool check_may_fail = false) {
  const fs::path out = dir / name;
  const auto r = runCli(args + " --out '" + out.string() + "'");
  BOOST_TEST_REQUIRE((r.exit_code == 0 || (check_may_fail && r.exit_code == 1)),
                     args << ": exit " << r.exit_code << ": " << r.err);
  return out;
}

/// summary.json without what measures the machine rather than the run.
std::string deterministicSummary(const fs::path& dir) {
  auto j = readJson(dir / "summary.json");
  BOOST_TEST_REQUIRE(j.contains("wall_time_s"));
  j.erase("wall_time_s");
  j.erase("simulated_seconds_per_wall_second");
  return j.dump();
}

void twiceIdentical(const std::string& args, const std::string& name) {
  const auto dir = scratchDirectory("determinism_" + name);
  const auto a = runInto(args, dir, "a");
  const auto b = runInto(args, dir, "b");
  for (const char* file : {"trajectory.csv", "events.csv"}) {
    const std::string ta = readText(a / file);
    BOOST_TEST_REQUIRE(!ta.empty(), name << ": " << file);
    BOOST_TEST((ta == readText(b / file)), name << ": " << file << " differs");
  }
  BOOST_TEST(deterministicSummary(a) == deterministicSummary(b), name << ": summary.json");
  fs::remove_all(dir);
}

void reportTwiceIdentical(const std::string& args, const std::string& name) {
  const auto dir = scratchDirectory("determinism_" + name);
  const auto a = runInto(args, dir, "a", true);
  const auto b = runInto(args, dir, "b", true);
  const std::string ra = readText(a / "report.json");
  BOOST_TEST_REQUIRE(!ra.empty(), name << ": report.json");
  BOOST_TEST((ra == readText(b / "report.json")), name << ": report.json differs");
  fs::remove_all(dir);
}

}  // namespace

BOOST_AUTO_TEST_CASE(simulate_cvode) {
  twiceIdentical("simulate --example double-mass --t-end 30 --no-figure --quiet", "simulate");
}

BOOST_AUTO_TEST_CASE(observe_cvode_and_exact) {
  twiceIdentical("observe --example double-mass --t-end 30 --no-figure --quiet", "observe");
  twiceIdentical("observe --example double-mass --t-end 30 --integrator exact --no-figure --quiet",
                 "observe_exact");
}

BOOST_AUTO_TEST_CASE(observe_replaying_a_log) {
  // The slave alone, driven by the events.csv of a master run.
  const auto dir = scratchDirectory("determinism_log");
  const auto master =
      runInto("simulate --example double-mass --t-end 30 --no-figure --quiet", dir, "master");
  twiceIdentical("observe --example double-mass --t-end 30 --no-figure --quiet --events '" +
                     (master / "events.csv").string() + "'",
                 "observe_log");
  fs::remove_all(dir);
}

BOOST_AUTO_TEST_CASE(certify_with_seed) {
  reportTwiceIdentical("certify --example double-mass --samples 200 --seed 7", "certify");
}

BOOST_AUTO_TEST_CASE(check_with_seed) {
  reportTwiceIdentical("check --example double-mass --t-end 20 --samples 100 --seed 3", "check");
}
