#define BOOST_TEST_MODULE analysis.periodic_orbit
#include <boost/test/unit_test.hpp>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <complex>
#include <numbers>

#include "impact_oscillator_closed_form.hpp"
#include "impactkit/analysis/periodic_orbit.hpp"
#include "impactkit/analysis/poincare_map.hpp"
#include "impactkit/core/examples/examples.hpp"

using namespace impactkit;

namespace {

// The impact oscillator's period-1 orbit by hand (tests/support/impact_oscillator_closed_form.hpp).
using Oscillator = impactkit::test::ImpactOscillatorClosedForm;

std::vector<std::complex<double>> byModulus(const Eigen::Vector2cd& v) {
  std::vector<std::complex<double>> s{v(0), v(1)};
  std::sort(s.begin(), s.end(), [](auto a, auto b) {
    return std::abs(a) != std::abs(b) ? std::abs(a) > std::abs(b) : a.imag() > b.imag();
  });
  return s;
}

// The closed-form orbit at `par`, from the guess of a plain stroboscopic transient.
Eigen::Vector2d closedFormOrbit(const Oscillator& o, const Eigen::Vector2d& tau_v_guess) {
  const Eigen::Vector2d tv = o.solve(tau_v_guess);
  BOOST_REQUIRE(o.residual(tv(0), tv(1)).norm() <= 1e-14);
  BOOST_REQUIRE(tv(1) > 0.0);
  return tv;
}

}  // namespace

BOOST_AUTO_TEST_CASE(period_one_orbit_and_multipliers_match_the_closed_form) {
  for (double e : {0.8, 0.5}) {
    BOOST_TEST_CONTEXT("e = " << e) {
      core::ImpactOscillatorParameters par;
      par.restitution = e;
      const Oscillator o(par);
      const core::LinearLagrangianSystem sys(core::impactOscillatorExample(par));
      const analysis::StroboscopicMap map(sys, {});
      BOOST_TEST(std::abs(map.forcingPeriod() - o.T) <= 1e-15);
      // Default guess: a transient of 30 periods from the example's initial state (rest).
      const Eigen::VectorXd guess = analysis::stroboscopicTransient(map, Eigen::Vector2d(0, 0), 30);
      const analysis::PeriodicOrbit orbit = analysis::findPeriodicOrbit(map, guess);
      BOOST_REQUIRE(orbit.events.size() == 1u);
      const auto& imp = orbit.events[0];
      const Eigen::Vector2d tv = closedFormOrbit(o, {imp.t, -imp.gamma_minus});
      const Eigen::Vector2d x_ref = o.stateAtZero(tv(0), tv(1));
      BOOST_TEST_INFO("orbit " << orbit.x0.transpose() << " vs " << x_ref.transpose());
      BOOST_TEST((orbit.x0 - x_ref).lpNorm<Eigen::Infinity>() <= 1e-9);
      BOOST_TEST(std::abs(imp.t - (tv(0) - o.T * std::floor(tv(0) / o.T))) <= 1e-9);
      BOOST_TEST(std::abs(-imp.gamma_minus - tv(1)) <= 1e-9);
      BOOST_TEST(std::abs(imp.gamma_plus - e * tv(1)) <= 1e-9);
      BOOST_TEST(orbit.residual <= 1e-12);
      BOOST_TEST(orbit.min_gap(0) == 0.0);
      BOOST_TEST(orbit.impacts_per_contact[0] == 1);
      const auto expected = byModulus(o.multipliers(tv(0), tv(1)));
      BOOST_REQUIRE(orbit.multipliers.size() == 2u);
      for (std::size_t k = 0; k < 2; ++k) {
        BOOST_TEST_INFO("mu " << k << ": " << orbit.multipliers[k].mu << " vs " << expected[k]);
        BOOST_TEST(std::abs(orbit.multipliers[k].mu - expected[k]) <= 1e-8);
        BOOST_TEST(std::abs(orbit.multipliers[k].modulus - std::abs(expected[k])) <= 1e-8);
      }
      BOOST_TEST(orbit.stable);
      BOOST_TEST_MESSAGE("e = " << e << ": x0 = " << orbit.x0.transpose() << ", mu = "
                                << orbit.multipliers[0].mu << ", " << orbit.multipliers[1].mu
                                << ", " << orbit.history.size() << " Newton evaluations");
    }
  }
}

BOOST_AUTO_TEST_CASE(newton_converges_quadratically) {
  const core::ImpactOscillatorParameters par;
  const core::LinearLagrangianSystem sys(core::impactOscillatorExample(par));
  const analysis::StroboscopicMap map(sys, {});
  const Eigen::VectorXd x = analysis::findPeriodicOrbit(map, analysis::stroboscopicTransient(
                                                                 map, Eigen::Vector2d(0, 0), 30))
                                .x0;
  // A perturbed guess (the same one-impact structure nearby).
  const Eigen::VectorXd guess = x + Eigen::Vector2d(0.01, -0.02);
  const analysis::PeriodicOrbit orbit = analysis::findPeriodicOrbit(map, guess);
  BOOST_TEST((orbit.x0 - x).lpNorm<Eigen::Infinity>() <= 1e-12);
  std::vector<double> r;
  for (const auto& h : orbit.history) {
    BOOST_TEST_MESSAGE("iteration " << h.iteration << ": |F| = " << h.residual
                                    << ", |dx| = " << h.step << ", lambda = " << h.lambda);
    r.push_back(h.residual);
  }
  // The last pair of iterates above round-off (|F_{n+1}| > 1e-13) with |F_n| < 1e-2: in the
  // quadratic regime |F_{n+1}| ~ C |F_n|^2, so log|F_{n+1}| / log|F_n| ~ 2 (+ log C / log|F_n|).
  int pairs = 0;
  for (std::size_t n = 0; n + 1 < r.size(); ++n) {
    if (!(r[n] < 1e-2 && r[n + 1] > 1e-13)) continue;
    const double ratio = std::log(r[n + 1]) / std::log(r[n]);
    BOOST_TEST_INFO("|F_" << n << "| = " << r[n] << ", |F_" << n + 1 << "| = " << r[n + 1]);
    BOOST_TEST(ratio >= 1.7);
    BOOST_TEST(ratio <= 2.5);
    BOOST_TEST_MESSAGE("log ratio " << ratio);
    ++pairs;
  }
  BOOST_TEST(pairs >= 1);
  for (const auto& h : orbit.history)
    if (h.iteration + 1 < static_cast<int>(orbit.history.size())) BOOST_TEST(h.lambda == 1.0);
}

BOOST_AUTO_TEST_CASE(period_two_orbit_after_the_period_doubling) {
  // omega = 2.56: the closed-form period-1 orbit has a real multiplier < -1 (it lost stability
  // through -1 between omega = 2.55 and 2.56); the run settles on a period-2 orbit (from about
  // omega = 2.58 on it does not settle: the stroboscopic samples look chaotic).
  core::ImpactOscillatorParameters par;
  par.omega = 2.56;
  const Oscillator o(par);
  const core::LinearLagrangianSystem sys(core::impactOscillatorExample(par));
  analysis::PoincareMapOptions one, two;
  two.period_multiple = 2;
  const analysis::StroboscopicMap P1(sys, one), P2(sys, two);
  const Eigen::VectorXd guess = analysis::stroboscopicTransient(P1, Eigen::Vector2d(0, 0), 200);
  const analysis::PeriodicOrbit orbit2 = analysis::findPeriodicOrbit(P2, guess);
  BOOST_TEST_MESSAGE("period 2: x0 = " << orbit2.x0.transpose()
                                       << ", mu = " << orbit2.multipliers[0].mu << ", "
                                       << orbit2.multipliers[1].mu);
  BOOST_TEST((P2(orbit2.x0) - orbit2.x0).lpNorm<Eigen::Infinity>() <= 1e-12);
  BOOST_TEST((P1(orbit2.x0) - orbit2.x0).lpNorm<Eigen::Infinity>() > 1e-3);  // not period 1
  BOOST_TEST(orbit2.stable);
  BOOST_TEST(orbit2.impacts_per_contact[0] == 2);
  // The period-1 orbit there (unstable), from the closed form's impact and its multipliers.
  const Eigen::Vector2d tv = closedFormOrbit(o, {-1.295, 0.40});
  const Eigen::Vector2d x1 = o.stateAtZero(tv(0), tv(1));
  const analysis::PeriodicOrbit orbit1 =
      analysis::findPeriodicOrbit(P1, x1 + Eigen::Vector2d(1e-4, 0));
  BOOST_TEST((orbit1.x0 - x1).lpNorm<Eigen::Infinity>() <= 1e-9);
  BOOST_TEST(!orbit1.stable);
  BOOST_TEST(orbit1.multipliers[0].where == "real < -1");
  const auto expected = byModulus(o.multipliers(tv(0), tv(1)));
  BOOST_TEST_MESSAGE("period 1: mu = " << expected[0] << ", " << expected[1]);
  BOOST_REQUIRE((expected[0].imag() == 0.0 && expected[0].real() < -1.0));
  for (std::size_t k = 0; k < 2; ++k)
    BOOST_TEST(std::abs(orbit1.multipliers[k].mu - expected[k]) <= 1e-8);
  // Identity: the period-1 orbit is a fixed point of P_2 with multipliers mu(P_1)^2.
  const analysis::PeriodicOrbit orbit1as2 = analysis::findPeriodicOrbit(P2, orbit1.x0);
  BOOST_TEST((orbit1as2.x0 - orbit1.x0).lpNorm<Eigen::Infinity>() <= 1e-12);
  for (std::size_t k = 0; k < 2; ++k) {
    const auto sq = orbit1.multipliers[k].mu * orbit1.multipliers[k].mu;
    BOOST_TEST_INFO("mu(P2) " << orbit1as2.multipliers[k].mu << " vs mu(P1)^2 " << sq);
    BOOST_TEST(std::abs(orbit1as2.multipliers[k].mu - sq) <= 1e-8 * std::max(1.0, std::abs(sq)));
  }
  BOOST_TEST(orbit1as2.multipliers[0].where == "real > 1");
}

BOOST_AUTO_TEST_CASE(a_grazing_orbit_is_refused) {
  // Without impacts the orbit is the particular solution x_p, amplitude R = sqrt(A^2 + B^2).
  // The stop at g_r = R (1 + 1e-9): the orbit touches it with zero velocity without impacting
  // (its flight's minimum gap 1e-9 R, within grazing_gap_tolerance of 0).
  core::ImpactOscillatorParameters par;
  par.omega = 2.5;
  const Oscillator free_o(par);
  const double R = std::hypot(free_o.A, free_o.B);
  par.g_r = R * (1.0 + 1e-9);
  const core::LinearLagrangianSystem sys(core::impactOscillatorExample(par));
  const analysis::StroboscopicMap map(sys, {});
  try {
    (void)analysis::findPeriodicOrbit(map, free_o.particular(0.0));
    BOOST_FAIL("a grazing orbit was accepted");
  } catch (const analysis::PeriodicOrbitError& e) {
    BOOST_TEST_MESSAGE(e.what());
    BOOST_TEST((e.reason() == analysis::PeriodicFailure::Grazing));
    BOOST_TEST((e.lastIterate() - free_o.particular(0.0)).lpNorm<Eigen::Infinity>() <= 1e-9);
    BOOST_TEST(std::string(e.what()).find("grazes") != std::string::npos);
  }
  // With the stop a little further (1e-3 R clearance) the same orbit is accepted, no impact.
  par.g_r = R * 1.001;
  const core::LinearLagrangianSystem sys2(core::impactOscillatorExample(par));
  const analysis::StroboscopicMap map2(sys2, {});
  const auto orbit = analysis::findPeriodicOrbit(map2, free_o.particular(0.0));
  BOOST_TEST(orbit.events.empty());
  BOOST_TEST(std::abs(orbit.min_gap(0) - 0.001 * R) <= 1e-9);
  BOOST_TEST((orbit.x0 - free_o.particular(0.0)).lpNorm<Eigen::Infinity>() <= 1e-9);
}

BOOST_AUTO_TEST_CASE(newton_failure_reports_the_last_iterate) {
  const core::LinearLagrangianSystem sys(core::impactOscillatorExample());
  const analysis::StroboscopicMap map(sys, {});
  analysis::PeriodicOrbitOptions opt;
  opt.max_iterations = 1;
  try {
    (void)analysis::findPeriodicOrbit(map, Eigen::Vector2d(-1.0, 2.0), opt);
    BOOST_FAIL("no failure");
  } catch (const analysis::PeriodicOrbitError& e) {
    BOOST_TEST_MESSAGE(e.what());
    BOOST_TEST((e.reason() == analysis::PeriodicFailure::NewtonFailed));
    BOOST_TEST(e.residual() > 1e-6);
    BOOST_TEST(e.lastIterate().size() == 2);
    BOOST_TEST(std::string(e.what()).find("last iterate") != std::string::npos);
  }
}

BOOST_AUTO_TEST_CASE(a_system_without_periodic_forcing_is_refused) {
  core::ImpactOscillatorParameters par;
  par.F = 0.0;
  const core::LinearLagrangianSystem unforced(core::impactOscillatorExample(par));
  try {
    const analysis::StroboscopicMap map(unforced, {});
    BOOST_FAIL("accepted");
  } catch (const laws::InputError& e) {
    BOOST_TEST(e.field() == "poincare.forcing");
  }
  core::SystemDescription d = core::impactOscillatorExample();
  d.forcing = core::HarmonicSignal(
      1, {core::Harmonic{Eigen::VectorXd::Constant(1, 1.0), 1.0, 0.0},
          core::Harmonic{Eigen::VectorXd::Constant(1, 0.1), std::numbers::sqrt2, 0.0}});
  const core::LinearLagrangianSystem incommensurate(d);
  try {
    const analysis::StroboscopicMap map(incommensurate, {});
    BOOST_FAIL("accepted");
  } catch (const laws::InputError& e) {
    BOOST_TEST(e.field() == "poincare.forcing");
    BOOST_TEST(std::string(e.what()).find("incommensurate") != std::string::npos);
  }
  // Commensurate 2 and 3 rad/s: the base frequency 1 rad/s (T = 2 pi).
  d.forcing =
      core::HarmonicSignal(1, {core::Harmonic{Eigen::VectorXd::Constant(1, 1.0), 2.0, 0.0},
                               core::Harmonic{Eigen::VectorXd::Constant(1, 0.1), 3.0, 0.0}});
  const core::LinearLagrangianSystem two_three(d);
  BOOST_TEST(std::abs(analysis::forcingFrequency(two_three) - 1.0) <= 1e-15);
  analysis::PoincareMapOptions bad;
  bad.period_multiple = 0;
  try {
    const analysis::StroboscopicMap map(two_three, bad);
    BOOST_FAIL("accepted");
  } catch (const laws::InputError& e) {
    BOOST_TEST(e.field() == "poincare.period_multiple");
  }
}
