#define BOOST_TEST_MODULE cli.basins
#include <boost/test/unit_test.hpp>

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "cli_runner.hpp"
#include "scratch_path.hpp"
#include "text_file.hpp"

using impactkit::test::readText;
using impactkit::test::runCli;
namespace fs = std::filesystem;

namespace {
fs::path scratch(const std::string& name) {
  return impactkit::test::scratchPath("cli_basins", name);
}
std::string q(const fs::path& p) {
  std::string s(1, '\'');
  s.append(p.string()).push_back('\'');
  return s;
}
}  // namespace

BOOST_AUTO_TEST_CASE(basins_end_to_end_with_an_orbit_file) {
  // omega = 2.3 (--parameter/--value): the period-1 orbit of `impactkit periodic` is the one
  // attractor on this box; every cell is classified to it, the map is drawn, resume is a no-op.
  const auto dir = scratch("grid"), p1 = scratch("p1");
  fs::create_directories(p1.parent_path());
  // The orbit at omega = 2.3 from a system file written by `example`.
  const auto file = scratch("osc23.yaml");
  auto text = runCli("example impact-oscillator").out;
  const auto at = text.find("omega: 2.5,");
  BOOST_REQUIRE(at != std::string::npos);
  text.replace(at, 11, "omega: 2.3,");
  impactkit::test::writeText(file, text);
  const auto orbit = runCli("periodic --system " + q(file) + " --quiet --no-figure --out " + q(p1));
  BOOST_TEST_REQUIRE(orbit.exit_code == 0, orbit.err);
  const std::string grid =
      "basins --example impact-oscillator --parameter omega --value 2.3 --x-range -1.2,0 "
      "--y-range -1.2,1.2 --resolution 4,3 --transient-periods 150 --quiet --orbits " +
      q(p1 / "summary.json") + " --out " + q(dir);
  const auto r = runCli(grid + " --threads 2");
  BOOST_TEST_REQUIRE(r.exit_code == 0, r.err);
  for (const char* f : {"cells.csv", "study.json", "summary.json", "basins.png", "basins.svg"})
    BOOST_TEST(fs::exists(dir / f), f);
  const auto s = nlohmann::json::parse(readText(dir / "summary.json"));
  BOOST_TEST(s["status"] == "complete");
  BOOST_TEST(s["attractors"].size() == 1u);
  BOOST_TEST(s["attractors"][0]["cells"] == 12);
  BOOST_TEST(s["other_cells"] == 0);
  const std::string cells = readText(dir / "cells.csv");
  BOOST_TEST(impactkit::test::lineCount(cells) == 13);
  const auto again = runCli(grid + " --resume --no-figure");
  BOOST_TEST_REQUIRE(again.exit_code == 0, again.err);
  BOOST_TEST(readText(dir / "cells.csv") == cells);
  const auto refused = runCli(grid);
  BOOST_TEST(refused.exit_code == 2);
  BOOST_TEST(refused.err.find("--resume") != std::string::npos, refused.err);
}

BOOST_AUTO_TEST_CASE(basins_classify_by_the_stable_orbits_of_a_continuation) {
  // `continue` over omega 2.5..2.62 with branch switching follows the period-1 orbit through its
  // period doubling at 2.5558 and the period-2 branch born there; at omega = 2.58 basins reads
  // that summary.json and keeps only the stable orbit there, the period-2 one (the period-1
  // orbit is unstable past the doubling), and classifies the grid by it. At omega = 2.3, below
  // the continued range, it says that no stable orbit is there.
  const auto cont = scratch("cont"), dir = scratch("from_cont");
  const auto c = runCli(
      "continue --example impact-oscillator --parameter omega --from 2.5 --to 2.62 "
      "--switch-branches --quiet --no-figure --out " +
      q(cont));
  BOOST_TEST_REQUIRE(c.exit_code == 0, c.err);
  const std::string grid =
      "basins --example impact-oscillator --x-range -1.2,0 --y-range -1.2,1.2 --resolution 3,3 "
      "--transient-periods 150 --quiet --no-figure --orbits " +
      q(cont / "summary.json") + " --out " + q(dir) + " --parameter omega --value ";
  const auto r = runCli(grid + "2.58");
  BOOST_TEST_REQUIRE(r.exit_code == 0, r.err);
  const auto s = nlohmann::json::parse(readText(dir / "summary.json"));
  BOOST_TEST_REQUIRE(s["attractors"].size() == 1u);
  BOOST_TEST(s["attractors"][0]["period"] == 2);
  BOOST_TEST(s["attractors"][0]["name"].get<std::string>().find("(period 2)") != std::string::npos);
  BOOST_TEST(s["attractors"][0]["cells"].get<int>() > 0);
  const auto none = runCli(grid + "2.3");
  BOOST_TEST(none.exit_code == 2);
  BOOST_TEST(none.err.find("error: --orbits: ") != std::string::npos, none.err);
  BOOST_TEST(none.err.find("no stable orbit at omega = 2.3") != std::string::npos, none.err);
  fs::remove_all(cont);
  fs::remove_all(dir);
}
