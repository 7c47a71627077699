#define BOOST_TEST_MODULE cli.continue
#include <boost/test/unit_test.hpp>

#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "cli_runner.hpp"
#include "impactkit/analysis/continuation.hpp"
#include "impactkit/analysis/continuation_report.hpp"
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
  return impactkit::test::scratchPath("cli_continue", name);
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
  if (!line.empty() && line.back() == ',') out.emplace_back();
  return out;
}
std::vector<std::string> lines(const std::string& text) {
  std::vector<std::string> out;
  std::stringstream s(text);
  for (std::string l; std::getline(s, l);) out.push_back(l);
  return out;
}
}  // namespace

BOOST_AUTO_TEST_CASE(continuation_with_branch_switching_end_to_end) {
  const auto dir = scratch("pd");
  const auto r = runCli(
      "continue --example impact-oscillator --parameter omega --from 2.5 --to 2.58 "
      "--switch-branches --max-period-multiple 2 --out " +
      q(dir));
  BOOST_TEST_REQUIRE(r.exit_code == 0, r.err);
  BOOST_TEST(r.err.find("PD") != std::string::npos, r.err);
  const auto rows = lines(readText(dir / "branches.csv"));
  BOOST_REQUIRE(rows.size() > 5u);
  BOOST_TEST(rows[0] ==
             "branch,point,parameter,period_multiple,norm,stable,x_0,x_1,mu_0_re,mu_0_im,mu_1_re,"
             "mu_1_im,event");
  // The library's continuation from the same guess (called directly): the same rows.
  analysis::ContinuationOptions o;
  o.parameter = analysis::parseSystemParameter("omega");
  o.from = 2.5;
  o.to = 2.58;
  o.switch_branches = true;
  o.max_period_multiple = 2;
  const core::LinearLagrangianSystem sys(core::impactOscillatorExample());
  const analysis::StroboscopicMap map(sys, {});
  const auto lib = analysis::continuePeriodicOrbit(
      core::impactOscillatorExample(),
      analysis::stroboscopicTransient(map, Eigen::Vector2d(0, 0), 100), o);
  std::size_t n = 0;
  for (const auto& b : lib.branches) n += b.points.size();
  BOOST_TEST(rows.size() == n + 1);
  int pd_rows = 0, period_two = 0;
  for (std::size_t i = 1; i < rows.size(); ++i) {
    const auto cells = split(rows[i]);
    BOOST_REQUIRE(cells.size() == 13u);
    if (cells[12] == "PD") ++pd_rows;
    if (cells[3] == "2") ++period_two;
    BOOST_TEST((cells[5] == "0" || cells[5] == "1"));
  }
  BOOST_TEST(pd_rows == 1);
  BOOST_TEST(period_two >= 3);
  BOOST_TEST(rows[1].find(",start") != std::string::npos);
  const auto j = nlohmann::json::parse(readText(dir / "summary.json"));
  BOOST_REQUIRE(j["special_points"].size() == 1u);
  const auto& pd = j["special_points"][0];
  BOOST_TEST(pd["type"] == "PD");
  const auto lib_pd = lib.specialPoints().at(0);
  BOOST_TEST(std::abs(pd["parameter"].get<double>() - lib_pd.parameter) <= 1e-15);
  BOOST_TEST(std::abs(pd["parameter"].get<double>() - 2.5557804110128) <= 1e-8);
  BOOST_TEST(pd["multipliers"].size() == 2u);
  BOOST_TEST(pd["x"].size() == 2u);
  BOOST_TEST(j["branches"].size() == 2u);
  BOOST_TEST(j["branches"][1]["period_multiple"] == 2);
  BOOST_TEST(j["branches"][1]["parent"] == 0);
  BOOST_TEST(j["parameter"]["name"] == "omega");
  BOOST_TEST(j["run"]["command_line"].get<std::string>().find("impactkit continue") !=
             std::string::npos);
  BOOST_TEST(fs::file_size(dir / "branches.png") > 1000u);
  BOOST_TEST(readText(dir / "branches.gp").find("dt 2") != std::string::npos);  // unstable
}

BOOST_AUTO_TEST_CASE(grazing_end_and_bad_parameter) {
  const auto dir = scratch("graze");
  // The stop moved in toward the free orbit's amplitude (~0.19026): the branch ends grazing.
  const auto r = runCli(
      "continue --example impact-oscillator --parameter gap[0] --from 0.25 --to 0.1 --x0 "
      "-0.190045248868778,0.0226244343891403 --no-figure --quiet --out " +
      q(dir));
  BOOST_TEST_REQUIRE(r.exit_code == 0, r.err);
  const auto rows = lines(readText(dir / "branches.csv"));
  BOOST_TEST(rows.back().substr(rows.back().rfind(',') + 1) == "graze");
  const auto j = nlohmann::json::parse(readText(dir / "summary.json"));
  BOOST_TEST(j["special_points"].back()["type"] == "graze");
  BOOST_TEST(std::abs(j["special_points"].back()["parameter"].get<double>() - 0.1902605977) <=
             1e-8);
  BOOST_TEST(!fs::exists(dir / "branches.png"));
  const auto bad = runCli(
      "continue --example impact-oscillator --parameter damping[0] --from 0.1 --to 0.2 --out " +
      q(scratch("bad")));
  BOOST_TEST(bad.exit_code == 2);
  BOOST_TEST(bad.err.find("--parameter") != std::string::npos, bad.err);
}
