// Numerical faults on simulate/observe through the real CLI: exit code 3, one line on stderr
// naming the failure, the simulated time and the last good state, and a valid partial output
// directory: trajectory.csv of whole lines up to the last good sample, summary.json with
// "status": "incomplete", the error and t_reached.

#define BOOST_TEST_MODULE cli.numerical_faults
#include <boost/test/unit_test.hpp>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "cli/cli_runner.hpp"
#include "cli/output_checks.hpp"

namespace fs = std::filesystem;
using namespace impactkit::test;

namespace {

double lastTime(const std::string& csv) {
  const auto end = csv.find_last_of('\n', csv.size() - 2);
  return std::stod(csv.substr(end + 1));
}

/// The checks every incomplete run must pass; returns t_reached.
double checkIncomplete(const CliResult& r, const fs::path& out, const std::string& fragment) {
  BOOST_TEST(r.exit_code == 3, r.err);
  BOOST_TEST(lineCount(r.err) == 1, r.err);
  BOOST_TEST(r.err.find("numerical failure: ") != std::string::npos, r.err);
  BOOST_TEST(r.err.find(fragment) != std::string::npos, r.err);
  BOOST_TEST(r.err.find("last good state t = ") != std::string::npos, r.err);
  const std::string csv = readText(out / "trajectory.csv");
  std::size_t lines = 0;
  std::string problem;
  BOOST_TEST(wholeCsv(csv, lines, problem), problem);
  BOOST_TEST_REQUIRE(lines >= 2u, "the header and at least the sample at t = 0");
  const auto summary = readJson(out / "summary.json");
  BOOST_TEST(summary["status"] == "incomplete");
  BOOST_TEST(summary["error"].get<std::string>().find(fragment) != std::string::npos);
  BOOST_TEST(summary["samples"].get<std::size_t>() == lines - 1);
  const double t_reached = summary["t_reached"].get<double>();
  BOOST_TEST(t_reached == lastTime(csv), "t_reached is the trajectory's last line");
  BOOST_TEST(t_reached < summary["t_end"].get<double>());
  // events.csv: streamed in whole lines, every event instant resolved up to the failure (all at
  // or before the last good sample: the pre-event sample comes before the event is logged).
  const std::string events = readText(out / "events.csv");
  std::size_t event_lines = 0;
  BOOST_TEST(wholeCsv(events, event_lines, problem), problem);
  BOOST_TEST(summary["events_streamed"].get<std::size_t>() + 1 == event_lines);
  std::istringstream in(events);
  std::string line;
  std::getline(in, line);
  BOOST_TEST(line == "t,contact,kind,gamma_minus,gamma_plus");
  while (std::getline(in, line)) BOOST_TEST(std::stod(line) <= t_reached, line);
  return t_reached;
}

/// The double-mass example (docs/examples/double-mass.yaml) with a forcing F(t) = (0, A sin(omega
/// t)) so large that the state overflows: validation accepts it (every entry is finite), the
/// run cannot represent it.
fs::path hugeForcingSystem(const fs::path& dir, const std::string& amplitude, double omega) {
  const fs::path file = dir / ("huge_forcing_" + std::to_string(omega) + ".yaml");
  std::ofstream(file) << "name: double-mass-huge-forcing\n"
                         "M: [[2, 0], [0, 2]]\n"
                         "C: [[0.04, -0.02], [-0.02, 0.02]]\n"
                         "K: [[2, -1], [-1, 1]]\n"
                         "W: [[1, 0], [0, 1]]\n"
                         "g_r: [-1.6, -1.5]\n"
                         "forcing: [{type: harmonic, amplitude: [0, "
                      << amplitude << "], omega: " << omega
                      << ", phase: 0}]\n"
                         "impact_law: {type: poisson, restitution: [0.8, 0.8]}\n"
                         "master: {q0: [1.6, 1.8], u0: [1, 1]}\n"
                         "slave: {q0: [1.6, 1.6], u0: [2, 1.3]}\n";
  return file;
}

/// Distinct event instants of an events.csv (the event cap counts instants, not entries).
std::vector<double> eventInstants(const fs::path& events_csv) {
  std::ifstream in(events_csv);
  std::string line;
  std::getline(in, line);  // header
  std::vector<double> t;
  while (std::getline(in, line)) {
    const double ti = std::stod(line);
    if (t.empty() || t.back() != ti) t.push_back(ti);
  }
  return t;
}

}  // namespace

BOOST_AUTO_TEST_CASE(event_cap_on_the_double_mass) {
  const auto dir = scratchDirectory("faults_cap");
  // A stale events.csv of an earlier run in the same directory must not survive (it is replaced
  // by this run's streamed one: see checkIncomplete's header check).
  fs::create_directories(dir / "capped");
  std::ofstream(dir / "capped" / "events.csv") << "t,contact,kind\n";
  const auto r = runCli(
      "simulate --example double-mass --t-end 60 --max-events-per-second 5 "
      "--no-figure --quiet --out '" +
      (dir / "capped").string() + "'");
  const double t_fail = checkIncomplete(r, dir / "capped", "max_events_per_second");

  // Independent check of where the cap tripped: the uncapped run's own event instants. The
  // engine counts instants in the window [t - 1, t]; the first instant whose window holds more
  // than 5 must be the failure instant (the last good sample is the one just before that event).
  const auto full =
      runCli("simulate --example double-mass --t-end " + std::to_string(t_fail + 1.0) +
             " --no-figure --quiet --out '" + (dir / "full").string() + "'");
  BOOST_TEST_REQUIRE(full.exit_code == 0, full.err);
  BOOST_TEST(readJson(dir / "full" / "summary.json")["status"] == "complete");
  const auto t = eventInstants(dir / "full" / "events.csv");
  double first_over = -1.0;
  for (std::size_t k = 0; k < t.size() && first_over < 0.0; ++k) {
    const auto in_window = std::count_if(t.begin(), t.begin() + static_cast<long>(k) + 1,
                                         [&](double s) { return s >= t[k] - 1.0; });
    if (in_window > 5) first_over = t[k];
  }
  BOOST_TEST(first_over == t_fail);
  // The capped run's events.csv is the uncapped run's up to the failure instant, line for line
  // (the same trajectory: the cap only stops it).
  const std::string capped = readText(dir / "capped" / "events.csv");
  const std::string uncapped = readText(dir / "full" / "events.csv");
  BOOST_TEST(capped.size() > std::string("t,contact,kind,gamma_minus,gamma_plus\n").size());
  BOOST_TEST(uncapped.compare(0, capped.size(), capped) == 0, "a prefix of the full log");
  BOOST_TEST(eventInstants(dir / "capped" / "events.csv").back() == t_fail);
  fs::remove_all(dir);
}

BOOST_AUTO_TEST_CASE(non_finite_state_is_a_failure_not_output) {
  // F = 1e308 sin(3 t) on mass 2: the exact flow's velocity passes the largest double within
  // the first output step (u_m2 = -inf at t = 0.01). Before the guard this run exited 0 with
  // -inf in every line of trajectory.csv.
  const auto dir = scratchDirectory("faults_nan");
  const auto system = hugeForcingSystem(dir, "1.0e308", 3.0);
  const auto r = runCli("simulate --system '" + system.string() +
                        "' --integrator exact --t-end 10 --no-figure --quiet --out '" +
                        (dir / "out").string() + "'");
  const double t_reached = checkIncomplete(r, dir / "out", "non-finite state (NaN or Inf)");
  // Nothing non-finite was written: every number of the trajectory parses as a finite double.
  const std::string csv = readText(dir / "out" / "trajectory.csv");
  BOOST_TEST(csv.find("inf") == std::string::npos);
  BOOST_TEST(csv.find("nan") == std::string::npos);
  BOOST_TEST(t_reached == 0.0, "the initial state is the last good one");
  fs::remove_all(dir);
}

BOOST_AUTO_TEST_CASE(cvode_failure_midway) {
  // CVODE may take at most max_internal_steps = 100000 steps between two outputs; with
  // --max-step 2e-6 and --dt-output 1 it runs out at t = 100000 * 2e-6 = 0.2 (CV_TOO_MUCH_WORK).
  const auto dir = scratchDirectory("faults_cvode");
  const auto r = runCli(
      "observe --example double-mass --t-end 5 --max-step 2e-6 --dt-output 1 "
      "--no-figure --quiet --out '" +
      (dir / "out").string() + "'");
  checkIncomplete(r, dir / "out", "CV_TOO_MUCH_WORK");
  // At most 100000 steps of at most 2e-6: CVODE gives up at t <= 0.2; its first steps are
  // shorter (the initial step and order ramp up), so a little before.
  const auto at = r.err.find("CVODE failed at t = ");
  BOOST_TEST_REQUIRE(at != std::string::npos, r.err);
  const double t_fail = std::stod(r.err.substr(at + 20));
  BOOST_TEST(t_fail <= 0.2);
  BOOST_TEST(t_fail > 0.1);
  const auto summary = readJson(dir / "out" / "summary.json");
  BOOST_TEST(summary["command"] == "observe");
  BOOST_TEST(summary.contains("V0"), "the observer's V collected so far is kept");
  fs::remove_all(dir);
}

BOOST_AUTO_TEST_CASE(lcp_without_a_solution) {
  // F = 1e308 sin(0.437 t) (the lower natural frequency): at the first impact the constraint
  // data overflow and the impact LCP has no (finite) solution.
  const auto dir = scratchDirectory("faults_lcp");
  const auto system = hugeForcingSystem(dir, "1.0e308", 0.437);
  const auto r = runCli("simulate --system '" + system.string() +
                        "' --integrator exact --t-end 100 --no-figure --quiet --out '" +
                        (dir / "out").string() + "'");
  const double t_reached = checkIncomplete(r, dir / "out", "LCP");
  BOOST_TEST(t_reached > 0.0);
  fs::remove_all(dir);
}
