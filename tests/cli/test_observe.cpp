#define BOOST_TEST_MODULE cli.observe
#include <boost/test/unit_test.hpp>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "cli_runner.hpp"
#include "scratch_path.hpp"
#include "text_file.hpp"

using impactkit::test::runCli;
namespace fs = std::filesystem;

namespace {
fs::path scratch(const std::string& name) {
  return impactkit::test::scratchPath("cli_observe", name);
}
nlohmann::json readJson(const fs::path& p) {
  std::ifstream in(p);
  return nlohmann::json::parse(in);
}
using impactkit::test::readText;
}  // namespace

BOOST_AUTO_TEST_CASE(observe_double_mass_writes_every_output) {
  const auto dir = scratch("dm");
  const auto r =
      runCli("observe --example double-mass --t-end 25 --quiet --out '" + dir.string() + "'");
  BOOST_TEST_REQUIRE(r.exit_code == 0, r.err);
  BOOST_TEST(r.err.empty());  // --quiet
  for (const char* f :
       {"trajectory.csv", "events.csv", "summary.json", "figure.png", "figure.svg", "figure.gp"}) {
    BOOST_TEST(fs::exists(dir / f), f);
  }
  const auto j = readJson(dir / "summary.json");
  for (const char* key : {"t_end", "V0", "V_end", "V_at", "max_V_increase", "max_V_increase_t",
                          "impacts_per_contact", "accumulations", "sync_time", "q_m_end", "u_m_end",
                          "q_m_at", "u_m_at", "first_impacts", "cvode", "wall_time_s"}) {
    BOOST_TEST(j.contains(key), key);
  }
  BOOST_TEST(j["t_end"].get<double>() == 25.0);
  BOOST_TEST(j["V0"].get<double>() == 1.11,
             boost::test_tools::tolerance(1e-12));  // eq. 47 at t = 0
  BOOST_TEST(j["V_at"].contains("20"));
  BOOST_TEST(!j["V_at"].contains("50"));
  BOOST_TEST(j["accumulations"].size() >= 1u);  // the one near t = 18 s
  BOOST_TEST(j["sync_time"].is_null());         // not synchronised to 1e-6 V0 by t = 25 s
  BOOST_TEST(j["first_impacts"][0]["contact"].get<int>() == 0);
  for (const char* key : {"steps", "rhs_evaluations", "root_evaluations", "reinitialisations"}) {
    BOOST_TEST(j["cvode"][key].get<long>() > 0, key);
  }
  const auto traj = readText(dir / "trajectory.csv");
  BOOST_TEST(
      traj.rfind("t,kind,q_m1,q_m2,u_m1,u_m2,q_s1,q_s2,u_s1,u_s2,g_m1,g_m2,g_s1,g_s2,V,V_1,V_2\n",
                 0) == 0);
  BOOST_TEST(traj.back() == '\n');
}

BOOST_AUTO_TEST_CASE(simulate_and_replaying_its_event_log) {
  const auto sim = scratch("sim");
  auto r = runCli("simulate --example double-mass --t-end 20 --quiet --no-figure --out '" +
                  sim.string() + "'");
  BOOST_TEST_REQUIRE(r.exit_code == 0, r.err);
  const auto j = readJson(sim / "summary.json");
  BOOST_TEST(!j.contains("V0"));  // the master's fields only
  BOOST_TEST(j["q_m_at"].contains("10"));
  BOOST_TEST(readText(sim / "trajectory.csv").rfind("t,kind,q_m1,q_m2,u_m1,u_m2,g_m1,g_m2\n", 0) ==
             0);
  const auto obs = scratch("replay");
  r = runCli("observe --example double-mass --t-end 20 --no-figure --events '" +
             (sim / "events.csv").string() + "' --out '" + obs.string() + "'");
  BOOST_TEST_REQUIRE(r.exit_code == 0, r.err);
  BOOST_TEST(r.err.find("wrote") != std::string::npos);  // not quiet: a final summary line
  const auto k = readJson(obs / "summary.json");
  BOOST_TEST(k["slave"]["events_from_file"].get<bool>());
  BOOST_TEST(k["slave"]["impacts"].get<long>() > 10);
}

BOOST_AUTO_TEST_CASE(bad_input_is_one_line_and_exit_code_2) {
  const auto dir = scratch("bad");
  auto expectBad = [&](const std::string& args, const std::string& needle) {
    const auto r = runCli(args + " --quiet --no-figure --out '" + dir.string() + "'");
    BOOST_TEST(r.exit_code == 2, args);
    BOOST_TEST(r.err.find(needle) != std::string::npos, r.err);
    BOOST_TEST(impactkit::test::lineCount(r.err) == 1, r.err);
  };
  expectBad("observe --example double-mass --t-end -1", "--t-end");
  expectBad("observe --example double-mass --t-end 10 --slave-q0 1,2,3", "--slave-q0");
  expectBad("observe --example double-mass --t-end 10 --slave-law elastic", "--slave-law");
  expectBad("observe --example double-mass --t-end 10 --rtol 0", "--rtol");
  expectBad("simulate --example nowhere --t-end 10", "--example");
  fs::create_directories(dir);
  std::ofstream(dir / "bad.csv") << "t,contact,kind\n1,0,impact\n0.5,1,impact\n";
  expectBad(
      "observe --example double-mass --t-end 10 --events '" + (dir / "bad.csv").string() + "'",
      "bad.csv:3");
}

BOOST_AUTO_TEST_CASE(report_times_are_sampled_whatever_the_output_grid) {
  const auto coarse = scratch("coarse"), fine = scratch("fine");
  auto r = runCli(
      "observe --example double-mass --t-end 12 --dt-output 0.3 --quiet --no-figure --out '" +
      coarse.string() + "'");
  BOOST_TEST_REQUIRE(r.exit_code == 0, r.err);
  r = runCli(
      "observe --example double-mass --t-end 12 --dt-output 0.05 --quiet --no-figure --out '" +
      fine.string() + "'");
  BOOST_TEST_REQUIRE(r.exit_code == 0, r.err);
  const auto a = readJson(coarse / "summary.json"), b = readJson(fine / "summary.json");
  for (const char* key : {"1", "2", "5", "10"}) {
    BOOST_TEST_REQUIRE(a["V_at"].contains(key), key);
    // The grid does not change the integration: same V at the report times up to round-off
    // of CVODE's interpolation at different output points.
    BOOST_TEST(a["V_at"][key].get<double>() == b["V_at"][key].get<double>(),
               boost::test_tools::tolerance(1e-7));
  }
}

BOOST_AUTO_TEST_CASE(newton_slave_runs_and_progress_is_silent_when_quiet) {
  const auto dir = scratch("newton");
  const auto r =
      runCli("observe --example beam --t-end 5 --slave-law newton --quiet --no-figure --out '" +
             dir.string() + "'");
  BOOST_TEST_REQUIRE(r.exit_code == 0, r.err);
  BOOST_TEST(r.err.empty());
  const auto j = readJson(dir / "summary.json");
  BOOST_TEST(j["slave"]["law"].get<std::string>() == "newton");
  BOOST_TEST(j["V_i_end"].size() == 3u);
}

BOOST_AUTO_TEST_CASE(summary_records_the_integrator_and_the_time_stepping_options) {
  // The options of summary.json say which integrator ran, and for the time stepper the scheme,
  // step and theta passed on the command line (so that a result can be rerun from its summary).
  const auto dir = scratch("options");
  auto r = runCli(
      "observe --example double-mass --t-end 1 --integrator timestep --scheme moreau-jean "
      "--step 2e-3 --theta 0.75 --quiet --no-figure --out '" +
      dir.string() + "'");
  BOOST_TEST_REQUIRE(r.exit_code == 0, r.err);
  const auto o = readJson(dir / "summary.json")["options"];
  BOOST_TEST(o["integrator"] == "timestep");
  BOOST_TEST(o["time_stepping"]["scheme"] == "moreau-jean");
  BOOST_TEST(o["time_stepping"]["step"].get<double>() == 2e-3);
  BOOST_TEST(o["time_stepping"]["theta"].get<double>() == 0.75);
  r = runCli(
      "observe --example double-mass --t-end 1 --integrator exact --quiet --no-figure --out '" +
      dir.string() + "'");
  BOOST_TEST_REQUIRE(r.exit_code == 0, r.err);
  const auto e = readJson(dir / "summary.json")["options"];
  BOOST_TEST(e["integrator"] == "exact");
  BOOST_TEST(!e.contains("time_stepping"));
  fs::remove_all(dir);
}
