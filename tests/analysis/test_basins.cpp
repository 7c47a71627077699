#define BOOST_TEST_MODULE analysis.basins
#include <boost/test/unit_test.hpp>

#include <fmt/format.h>

#include <cmath>
#include <filesystem>
#include <optional>

#include "impactkit/analysis/basins.hpp"
#include "impactkit/analysis/bifurcation_diagram.hpp"
#include "impactkit/analysis/periodic_orbit.hpp"
#include "impactkit/analysis/poincare_map.hpp"
#include "impactkit/core/examples/examples.hpp"
#include "impactkit/laws/errors.hpp"
#include "scratch_path.hpp"
#include "text_file.hpp"

using namespace impactkit;
namespace fs = std::filesystem;

namespace {

fs::path scratch(const std::string& name) {
  return test::scratchPath("basins", name);
}

analysis::BasinOptions grid(const fs::path& out) {
  analysis::BasinOptions o;
  o.x_lo = -1.2;
  o.x_hi = 0.0;
  o.y_lo = -1.2;
  o.y_hi = 1.2;
  o.nx = 5;
  o.ny = 5;
  o.transient_periods = 150;
  o.threads = 1;
  o.figure = false;
  o.out = out;
  return o;
}

}  // namespace

BOOST_AUTO_TEST_CASE(one_attractor_every_cell_reaches_the_period_one_orbit) {
  // omega = 2.3: the stable period-1 orbit is the one attractor on this box (at omega = 2.5 a
  // stable period-3 orbit coexists with it: docs/periodic.md, "Basins"); every cell is classified
  // to the orbit found by Newton shooting (given as --orbits), and without orbits the clustering
  // finds exactly one period-1 attractor at that orbit.
  core::ImpactOscillatorParameters par;
  par.omega = 2.3;
  const auto d = core::impactOscillatorExample(par);
  const core::LinearLagrangianSystem sys(d);
  const analysis::StroboscopicMap map(sys, {});
  const auto orbit = analysis::findPeriodicOrbit(
      map, analysis::stroboscopicTransient(map, Eigen::Vector2d(0, 0), 30));
  auto o = grid(scratch("one"));
  o.orbits.push_back({"p1", orbit.x0, 1});
  const auto r = analysis::runBasins(d, o);
  BOOST_REQUIRE(r.complete);
  BOOST_TEST(r.cells_failed == 0);
  BOOST_TEST(r.cells_per_attractor[0] == 25);
  auto c = grid(scratch("cluster"));
  c.threads = 2;
  const auto k = analysis::runBasins(d, c);
  BOOST_REQUIRE(k.attractors == 1);
  BOOST_TEST(k.cells_per_attractor[0] == 25);
  BOOST_TEST((k.cells[0].representative - orbit.x0).lpNorm<Eigen::Infinity>() <= 1e-5);
}

BOOST_AUTO_TEST_CASE(coexisting_attractors_and_cells_checked_by_a_long_run) {
  // omega = 2.6: the stable period-2 orbit coexists with an attractor without a period (the
  // run from rest). Each sampled cell's class must agree with a direct run of 1000 periods of
  // its initial state: on the orbit (its two points within 1e-5) or not.
  core::ImpactOscillatorParameters par;
  par.omega = 2.6;
  const auto d = core::impactOscillatorExample(par);
  const core::LinearLagrangianSystem sys(d);
  analysis::PoincareMapOptions two;
  two.period_multiple = 2;
  const analysis::StroboscopicMap P2(sys, two);
  const auto orbit = analysis::findPeriodicOrbit(P2, Eigen::Vector2d(-0.36, 0.1));
  BOOST_REQUIRE(orbit.stable);
  auto o = grid(scratch("two"));
  o.nx = o.ny = 8;
  o.orbits.push_back({"p2", orbit.x0, 2});
  o.threads = 2;
  const auto r = analysis::runBasins(d, o);
  BOOST_REQUIRE(r.complete);
  BOOST_TEST_MESSAGE("period-2: " << r.cells_per_attractor[0]
                                  << " cells, other: " << r.cells_per_attractor[1]);
  BOOST_TEST(r.cells_per_attractor[0] > 0);  // both basins are on this grid
  BOOST_TEST(r.cells_per_attractor[1] > 0);
  const Eigen::VectorXd x1 = analysis::StroboscopicMap(sys, {})(orbit.x0);
  for (std::size_t k = 0; k < r.cells.size(); k += 7) {
    const auto& cell = r.cells[k];
    const auto run =
        analysis::runSection(sys, Eigen::Vector2d(cell.x, cell.y), 998, 1000, {}, o.simulation);
    BOOST_REQUIRE(run.samples.size() == 2u);
    bool on_orbit = true;
    for (const auto& s : run.samples)
      on_orbit = on_orbit && std::min((s.x - orbit.x0).lpNorm<Eigen::Infinity>(),
                                      (s.x - x1).lpNorm<Eigen::Infinity>()) <= 1e-5;
    BOOST_TEST_INFO("cell (" << cell.x << ", " << cell.y << ")");
    BOOST_TEST(on_orbit == (cell.attractor == 0));
  }
  // Resume after a cut cells.csv gives the same file.
  const std::string cells = test::readText(o.out / "cells.csv");
  auto again = o;
  again.out = scratch("two_resumed");
  fs::create_directories(again.out);
  fs::copy_file(o.out / "study.json", again.out / "study.json");
  test::writeText(again.out / "cells.csv", cells.substr(0, cells.size() / 2 + 3));
  again.resume = true;
  again.threads = 1;
  BOOST_REQUIRE(analysis::runBasins(d, again).complete);
  BOOST_TEST(test::readText(again.out / "cells.csv") == cells);
}

BOOST_AUTO_TEST_CASE(bad_options_name_their_field) {
  const auto d = core::impactOscillatorExample();
  auto expect = [&](analysis::BasinOptions o, const std::string& field) {
    try {
      (void)analysis::runBasins(d, o);
      BOOST_FAIL("no throw for " << field);
    } catch (const laws::InputError& e) {
      BOOST_TEST(e.field() == field, e.what());
    }
  };
  const auto o = grid(scratch("bad"));
  auto p = o;
  p.x_coordinate = "q1";
  expect(p, "basins.x_coordinate");
  p = o;
  p.y_coordinate = "q0";
  expect(p, "basins.y_coordinate");
  p = o;
  p.x_hi = p.x_lo;
  expect(p, "basins.x_range");
  p = o;
  p.nx = 0;
  expect(p, "basins.resolution");
  p = o;
  p.tolerance = 0;
  expect(p, "basins.tolerance");
  p = o;
  p.max_period = 0;
  expect(p, "basins.max_period");
  p = o;
  p.orbits.push_back({"x", Eigen::Vector3d(0, 0, 0), 1});
  expect(p, "basins.orbits");
}

namespace {

// A continuation's directory as `impactkit continue` writes it (summary.json: parameter.name,
// branches; branches.csv: branch, point, parameter, period_multiple, norm, stable, x_i, mu_i,
// event) holding, per branch, the orbits found by Newton shooting at the given omegas, each from
// the one before (the first from `guess`, or from a 30-period transient from rest without one).
struct Branch {
  int period_multiple = 1;
  std::optional<Eigen::Vector2d> guess;
  std::vector<double> omegas;
};

fs::path continuation(const std::string& name, const std::vector<Branch>& branches) {
  const auto dir = scratch(name);
  fs::create_directories(dir);
  std::string csv =
      "branch,point,parameter,period_multiple,norm,stable,x_0,x_1,"
      "mu_0_re,mu_0_im,mu_1_re,mu_1_im,event\n";
  for (std::size_t b = 0; b < branches.size(); ++b) {
    std::optional<Eigen::VectorXd> guess;
    if (branches[b].guess) guess = *branches[b].guess;
    for (std::size_t k = 0; k < branches[b].omegas.size(); ++k) {
      core::ImpactOscillatorParameters par;
      par.omega = branches[b].omegas[k];
      const core::LinearLagrangianSystem sys(core::impactOscillatorExample(par));
      analysis::PoincareMapOptions mo;
      mo.period_multiple = branches[b].period_multiple;
      const analysis::StroboscopicMap map(sys, mo);
      if (!guess) guess = analysis::stroboscopicTransient(map, Eigen::Vector2d(0, 0), 30);
      const auto orbit = analysis::findPeriodicOrbit(map, *guess);
      guess = orbit.x0;
      csv +=
          fmt::format("{},{},{:.17g},{},1,{},{:.17g},{:.17g},0,0,0,0,regular\n", b, k, par.omega,
                      branches[b].period_multiple, orbit.stable ? 1 : 0, orbit.x0(0), orbit.x0(1));
    }
  }
  test::writeText(dir / "branches.csv", csv);
  test::writeText(dir / "summary.json",
                  R"({"system": "impact-oscillator", "parameter": {"name": "omega"}, )"
                  R"("branches": []})");
  return dir / "summary.json";
}

core::SystemDescription oscillatorAt(double omega) {
  core::ImpactOscillatorParameters par;
  par.omega = omega;
  return core::impactOscillatorExample(par);
}

}  // namespace

BOOST_AUTO_TEST_CASE(a_continuations_stable_orbits_at_the_basins_value) {
  // The period-1 branch continued over omega 2.3..2.4 (stable): at 2.35 the orbit read from it
  // (the interpolated guess, refined by shooting) is the one Newton finds from a transient.
  const auto summary = continuation("cont_p1", {{1, std::nullopt, {2.3, 2.4}}});
  const auto d = oscillatorAt(2.35);
  const auto orbits = analysis::readKnownOrbits(summary, d);
  BOOST_REQUIRE(orbits.size() == 1u);
  BOOST_TEST(orbits[0].period_multiple == 1);
  BOOST_TEST(orbits[0].name == "branch 0 (period 1)");
  const core::LinearLagrangianSystem sys(d);
  const analysis::StroboscopicMap map(sys, {});
  const auto direct = analysis::findPeriodicOrbit(
      map, analysis::stroboscopicTransient(map, Eigen::Vector2d(0, 0), 30));
  BOOST_TEST((orbits[0].x0 - direct.x0).lpNorm<Eigen::Infinity>() <= 1e-9);

  // Outside the branch's range: said so, naming the value and the range.
  try {
    (void)analysis::readKnownOrbits(summary, oscillatorAt(2.5));
    BOOST_FAIL("no throw");
  } catch (const laws::InputError& e) {
    BOOST_TEST(e.field() == "basins.orbits");
    const std::string m = e.what();
    BOOST_TEST(m.find("no stable orbit at omega = 2.5") != std::string::npos, m);
    BOOST_TEST(m.find("covers [2.3, 2.4]") != std::string::npos, m);
  }
}

BOOST_AUTO_TEST_CASE(past_the_period_doubling_the_period_two_orbit_is_picked) {
  // Beyond the first period doubling (omega = 2.5558) the period-1 orbit is unstable and a
  // stable period-2 orbit exists (docs/periodic.md): at omega = 2.59 only the period-2 branch's
  // orbit is picked, and it is the orbit shooting finds directly there (up to the cycle's
  // phase: x0 or P(x0)). With the period-1 branch alone, the refusal names its instability.
  const Branch p1{1, std::nullopt, {2.5, 2.58, 2.6}};
  const Branch p2{2, Eigen::Vector2d(-0.36, 0.1), {2.6, 2.58}};
  const auto d = oscillatorAt(2.59);
  const auto orbits = analysis::readKnownOrbits(continuation("cont_pd", {p1, p2}), d);
  BOOST_REQUIRE(orbits.size() == 1u);
  BOOST_TEST(orbits[0].period_multiple == 2);
  BOOST_TEST(orbits[0].name == "branch 1 (period 2)");
  const core::LinearLagrangianSystem sys(d);
  analysis::PoincareMapOptions two;
  two.period_multiple = 2;
  const auto direct =
      analysis::findPeriodicOrbit(analysis::StroboscopicMap(sys, two), Eigen::Vector2d(-0.36, 0.1));
  BOOST_REQUIRE(direct.stable);
  const Eigen::VectorXd other = analysis::StroboscopicMap(sys, {})(direct.x0);
  BOOST_TEST(std::min((orbits[0].x0 - direct.x0).lpNorm<Eigen::Infinity>(),
                      (orbits[0].x0 - other).lpNorm<Eigen::Infinity>()) <= 1e-9);
  try {
    (void)analysis::readKnownOrbits(continuation("cont_unstable", {p1}), d);
    BOOST_FAIL("no throw");
  } catch (const laws::InputError& e) {
    const std::string m = e.what();
    BOOST_TEST(m.find("branch 0 (period 1) is unstable there") != std::string::npos, m);
  }
  // The basins classify by it: some cells of a small grid reach it.
  auto o = grid(scratch("pd_grid"));
  o.nx = o.ny = 4;
  o.orbits = orbits;
  const auto r = analysis::runBasins(d, o);
  BOOST_REQUIRE(r.complete);
  BOOST_TEST(r.attractors == 1);
  BOOST_TEST(r.cells_per_attractor[0] > 0);
}
