#define BOOST_TEST_MODULE analysis.impact_map
#include <boost/test/unit_test.hpp>

#include <cmath>
#include <set>

#include "impact_oscillator_closed_form.hpp"
#include "impactkit/analysis/impact_map.hpp"
#include "impactkit/analysis/periodic_orbit.hpp"
#include "impactkit/analysis/poincare_map.hpp"
#include "impactkit/core/examples/examples.hpp"
#include "impactkit/laws/errors.hpp"

using namespace impactkit;

namespace {

// After 200 forcing periods from rest the run is on the stable period-1 orbit to round-off
// (|mu| = 0.706 at omega = 2.5: 0.706^200 ~ 1e-30), so every impact point of the last 20
// periods must be the closed form's (phase tau mod T, gamma- = -v, x- = (g_r, v)) to the
// accuracy of the exact integrator's event location (round-off in time: 1e-9 is a margin of
// several decades over what is seen, ~1e-13).
constexpr double kPointTolerance = 1e-9;

}  // namespace

BOOST_AUTO_TEST_CASE(impact_points_of_the_period_one_orbit_match_the_closed_form) {
  for (double e : {0.8, 0.5}) {
    BOOST_TEST_CONTEXT("e = " << e) {
      core::ImpactOscillatorParameters par;
      par.restitution = e;
      const test::ImpactOscillatorClosedForm o(par);
      const core::LinearLagrangianSystem sys(core::impactOscillatorExample(par));
      const double T = o.T;
      const auto points = analysis::impactSection(sys, Eigen::Vector2d(0, 0), 180 * T, 200 * T, {});
      // One impact per period.
      BOOST_REQUIRE(points.size() == 20u);
      const Eigen::Vector2d tv = o.solve({points.back().phase, -points.back().gamma_minus});
      BOOST_REQUIRE(o.residual(tv(0), tv(1)).norm() <= 1e-14);
      const double tau = tv(0) - T * std::floor(tv(0) / T);
      for (const auto& p : points) {
        BOOST_TEST_INFO("t = " << p.t << ", phase " << p.phase << " vs " << tau << ", gamma- "
                               << p.gamma_minus << " vs " << -tv(1));
        BOOST_TEST(std::abs(p.phase - tau) <= kPointTolerance);
        BOOST_TEST(std::abs(p.gamma_minus + tv(1)) <= kPointTolerance);
        BOOST_TEST(std::abs(p.gamma_plus - e * tv(1)) <= kPointTolerance);
        BOOST_TEST(std::abs(p.x(0) - par.g_r) <= kPointTolerance);
        BOOST_TEST(std::abs(p.x(1) - tv(1)) <= kPointTolerance);
        BOOST_TEST(std::abs(p.t - T * std::floor(p.t / T) - p.phase) <= 1e-12);
      }
    }
  }
}

BOOST_AUTO_TEST_CASE(impact_points_of_the_period_two_orbit_are_the_shooting_orbits_impacts) {
  // omega = 2.56, after the period doubling: the section alternates between the two impacts of
  // the period-2 orbit found by Newton shooting on P_2 (a second algorithm).
  core::ImpactOscillatorParameters par;
  par.omega = 2.56;
  const core::LinearLagrangianSystem sys(core::impactOscillatorExample(par));
  analysis::PoincareMapOptions two;
  two.period_multiple = 2;
  const analysis::StroboscopicMap P1(sys, {}), P2(sys, two);
  const double T = P1.forcingPeriod();
  const auto orbit = analysis::findPeriodicOrbit(
      P2, analysis::stroboscopicTransient(P1, Eigen::Vector2d(0, 0), 200));
  BOOST_REQUIRE(orbit.impacts_per_contact[0] == 2);
  // Started on the orbit: every impact in 40 periods is one of the orbit's two.
  const auto points = analysis::impactSection(sys, orbit.x0, 0.0, 40 * T, {});
  BOOST_REQUIRE(points.size() == 40u);
  std::set<int> seen;
  for (const auto& p : points) {
    int which = -1;
    for (int k = 0; k < static_cast<int>(orbit.events.size()); ++k) {
      const auto& ev = orbit.events[static_cast<std::size_t>(k)];
      if (ev.kind != core::EventKind::Impact) continue;
      if (std::abs(analysis::forcingPhase(ev.t, T) - p.phase) <= 1e-8 &&
          std::abs(ev.gamma_minus - p.gamma_minus) <= 1e-8)
        which = k;
    }
    BOOST_TEST_INFO("impact at t = " << p.t << " phase " << p.phase << " gamma- " << p.gamma_minus);
    BOOST_TEST(which >= 0);
    seen.insert(which);
  }
  BOOST_TEST(seen.size() == 2u);  // two distinct impact points, alternating
  for (std::size_t n = 2; n < points.size(); ++n)
    BOOST_TEST(std::abs(points[n].phase - points[n - 2].phase) <= 1e-8);
  BOOST_TEST(std::abs(points[1].phase - points[0].phase) > 1e-3);
}

BOOST_AUTO_TEST_CASE(bad_input_names_its_field) {
  const core::LinearLagrangianSystem sys(core::impactOscillatorExample());
  analysis::ImpactSectionOptions o;
  o.contact = 1;
  try {
    (void)analysis::impactSection(sys, Eigen::Vector2d(0, 0), 0.0, 10.0, o);
    BOOST_FAIL("no throw");
  } catch (const laws::InputError& e) {
    BOOST_TEST(e.field() == "impact_map.contact");
  }
  try {
    (void)analysis::impactSection(sys, Eigen::Vector3d(0, 0, 0), 0.0, 10.0, {});
    BOOST_FAIL("no throw");
  } catch (const laws::InputError& e) {
    BOOST_TEST(e.field() == "impact_map.x0");
  }
}
