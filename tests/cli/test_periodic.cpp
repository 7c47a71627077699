#define BOOST_TEST_MODULE cli.periodic
#include <boost/test/unit_test.hpp>

#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

#include "cli_runner.hpp"
#include "impactkit/analysis/periodic_orbit.hpp"
#include "impactkit/core/examples/examples.hpp"
#include "scratch_path.hpp"
#include "text_file.hpp"

using impactkit::test::readText;
using impactkit::test::runCli;
namespace fs = std::filesystem;
namespace analysis = impactkit::analysis;
namespace core = impactkit::core;

namespace {
fs::path scratch(const std::string& name) {
  return impactkit::test::scratchPath("cli_periodic", name);
}
std::string q(const fs::path& p) {
  std::string s(1, '\'');
  s.append(p.string()).push_back('\'');
  return s;
}
std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> out;
  std::stringstream s(line);
  for (std::string cell; std::getline(s, cell, ',');) out.push_back(cell);
  return out;
}
}  // namespace

BOOST_AUTO_TEST_CASE(period_one_orbit_end_to_end) {
  const auto dir = scratch("p1");
  const auto r =
      runCli("periodic --example impact-oscillator --transient-periods 30 --out " + q(dir));
  BOOST_TEST_REQUIRE(r.exit_code == 0, r.err);
  BOOST_TEST(r.err.find("period-1 orbit (stable)") != std::string::npos, r.err);
  const auto j = nlohmann::json::parse(readText(dir / "summary.json"));
  // The library's orbit from the same guess (a second path: the library called directly).
  const core::LinearLagrangianSystem sys(core::impactOscillatorExample());
  const analysis::StroboscopicMap map(sys, {});
  const auto orbit = analysis::findPeriodicOrbit(
      map, analysis::stroboscopicTransient(map, Eigen::Vector2d(0, 0), 30));
  BOOST_TEST(std::abs(j["orbit"]["x0"][0].get<double>() - orbit.x0(0)) <= 1e-15);
  BOOST_TEST(std::abs(j["orbit"]["x0"][1].get<double>() - orbit.x0(1)) <= 1e-15);
  BOOST_TEST(j["orbit"]["period_multiple"] == 1);
  BOOST_TEST(std::abs(j["orbit"]["period"].get<double>() - 2.0 * std::numbers::pi / 2.5) <= 1e-15);
  BOOST_TEST(j["stability"] == "stable");
  BOOST_TEST(j["events"].size() == 1u);
  BOOST_TEST(j["contacts"][0]["impacts"] == 1);
  BOOST_TEST(j["contacts"][0]["min_gap"] == 0.0);
  BOOST_REQUIRE(j["multipliers"].size() == 2u);
  for (const auto& mu : j["multipliers"]) {
    const double re = mu["re"], im = mu["im"], mod = mu["modulus"];
    BOOST_TEST(std::abs(std::hypot(re, im) - mod) <= 1e-15);
    BOOST_TEST(mu["where"] == "inside");
  }
  BOOST_TEST(j["newton"]["history"].size() >= 2u);
  BOOST_TEST(j["run"]["command_line"].get<std::string>().find("impactkit periodic") == 0u);
  // orbit.csv: one period, starting and ending at x0 (periodic), with the impact's two sides.
  std::stringstream csv(readText(dir / "orbit.csv"));
  std::string line;
  std::getline(csv, line);
  BOOST_TEST(line == "t,kind,q_1,u_1,g_1");
  std::vector<std::vector<std::string>> rows;
  while (std::getline(csv, line)) rows.push_back(split(line));
  BOOST_REQUIRE(rows.size() > 100u);
  BOOST_TEST(std::stod(rows.front()[0]) == 0.0);
  BOOST_TEST(std::abs(std::stod(rows.back()[0]) - 2.0 * std::numbers::pi / 2.5) <= 1e-12);
  for (int c : {2, 3})
    BOOST_TEST(std::abs(std::stod(rows.back()[c]) - std::stod(rows.front()[c])) <= 1e-11);
  int before = 0, after = 0;
  for (const auto& row : rows) {
    before += row[1] == "before";
    after += row[1] == "after";
    BOOST_TEST(std::stod(row[4]) >= -1e-12);  // never penetrating
  }
  BOOST_TEST(before == 1);
  BOOST_TEST(after == 1);
  BOOST_TEST(fs::exists(dir / "orbit.png"));
  BOOST_TEST(fs::exists(dir / "orbit_events.csv"));
}

BOOST_AUTO_TEST_CASE(refusals_exit_3_with_the_last_iterate) {
  const auto dir = scratch("graze");
  const auto g = runCli(
      "periodic --system tests/data/periodic/grazing.yaml --transient-periods 0 "
      "--quiet --out " +
          q(dir),
      IMPACTKIT_SOURCE_DIR);
  BOOST_TEST(g.exit_code == 3, g.err);
  BOOST_TEST(g.err.find("the orbit grazes") != std::string::npos, g.err);
  BOOST_TEST(g.err.find("orbit state (") != std::string::npos, g.err);
  BOOST_TEST(!fs::exists(dir / "summary.json"));
  const auto n = runCli(
      "periodic --example impact-oscillator --x0 -1,2 --max-iterations 1 "
      "--quiet --out " +
      q(scratch("newton")));
  BOOST_TEST(n.exit_code == 3, n.err);
  BOOST_TEST(n.err.find("last iterate (") != std::string::npos, n.err);
}
