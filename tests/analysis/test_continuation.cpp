#define BOOST_TEST_MODULE analysis.continuation
#include <boost/test/unit_test.hpp>

#include <Eigen/Dense>
#include <algorithm>
#include <boost/math/tools/toms748_solve.hpp>
#include <cmath>
#include <complex>
#include <iomanip>
#include <numbers>

#include "impact_oscillator_closed_form.hpp"
#include "impactkit/analysis/continuation.hpp"
#include "impactkit/analysis/poincare_map.hpp"
#include "impactkit/core/examples/examples.hpp"

using namespace impactkit;

namespace {

// The impact oscillator's period-1 orbit by hand (tests/support/impact_oscillator_closed_form.hpp).
using Oscillator = test::ImpactOscillatorClosedForm;

std::vector<std::complex<double>> byModulus(const Eigen::Vector2cd& v) {
  std::vector<std::complex<double>> s{v(0), v(1)};
  std::sort(s.begin(), s.end(), [](auto a, auto b) {
    return std::abs(a) != std::abs(b) ? std::abs(a) > std::abs(b) : a.imag() > b.imag();
  });
  return s;
}

// The closed form's det(S H(T) + I) at omega: zero where a multiplier is -1. (tau, v) follows
// the root from `tv` (updated).
double pdCondition(double omega, Eigen::Vector2d& tv) {
  core::ImpactOscillatorParameters par;
  par.omega = omega;
  const Oscillator o(par);
  tv = o.solve(tv);
  BOOST_REQUIRE(o.residual(tv(0), tv(1)).norm() <= 1e-13);
  return (o.saltation(tv(0), tv(1)) * o.H(o.T) + Eigen::Matrix2d::Identity()).determinant();
}

analysis::ContinuationOptions oscillatorOptions(const std::string& parameter, double from,
                                                double to) {
  analysis::ContinuationOptions o;
  o.parameter = analysis::parseSystemParameter(parameter);
  o.from = from;
  o.to = to;
  return o;
}

// The stroboscopic state after a transient of the oscillator at its defaults with the parameter
// set to `value`.
Eigen::VectorXd transientGuess(const analysis::ContinuationOptions& o, int periods = 100) {
  const core::LinearLagrangianSystem sys =
      analysis::systemAtParameter(o.parameter, core::impactOscillatorExample(), o.from);
  const analysis::StroboscopicMap map(sys, {});
  return analysis::stroboscopicTransient(map, Eigen::Vector2d(0, 0), periods);
}

const analysis::ContinuationPoint* firstEvent(const analysis::ContinuationBranch& b,
                                              analysis::ContinuationEvent e) {
  for (const auto& p : b.points)
    if (p.event == e) return &p;
  return nullptr;
}

}  // namespace

BOOST_AUTO_TEST_CASE(continued_branch_matches_the_closed_form) {
  // omega from 2.3 up through the period doubling (~2.5558) to 2.6: the period-1 branch.
  const auto o = oscillatorOptions("omega", 2.3, 2.6);
  const auto r =
      analysis::continuePeriodicOrbit(core::impactOscillatorExample(), transientGuess(o), o);
  BOOST_REQUIRE(r.branches.size() == 1u);
  const auto& b = r.branches[0];
  BOOST_TEST_MESSAGE(b.points.size() << " points: " << b.stop_reason);
  BOOST_TEST(b.points.size() >= 8u);
  BOOST_TEST(b.stop_reason.find("bound") != std::string::npos);
  BOOST_TEST(std::abs(b.points.back().parameter - 2.6) <= 1e-10);
  // The closed form followed point by point (Newton from the previous point's (tau, v); the
  // first guess from the library's own impact at omega = 2.3 via a plain shooting).
  core::ImpactOscillatorParameters par;
  par.omega = 2.3;
  const core::LinearLagrangianSystem sys(core::impactOscillatorExample(par));
  const analysis::StroboscopicMap map(sys, {});
  const auto first = analysis::findPeriodicOrbit(map, b.points[0].x);
  BOOST_REQUIRE(first.events.size() == 1u);
  Eigen::Vector2d tv(first.events[0].t, -first.events[0].gamma_minus);
  double worst_x = 0.0, worst_mu = 0.0;
  for (const auto& p : b.points) {
    par.omega = p.parameter;
    const Oscillator osc(par);
    tv = osc.solve(tv);
    BOOST_REQUIRE(osc.residual(tv(0), tv(1)).norm() <= 1e-13);
    const Eigen::Vector2d x_ref = osc.stateAtZero(tv(0), tv(1));
    const auto mu_ref = byModulus(osc.multipliers(tv(0), tv(1)));
    BOOST_TEST_INFO("omega = " << p.parameter << ": " << p.x.transpose() << " vs "
                               << x_ref.transpose());
    BOOST_TEST((p.x - x_ref).lpNorm<Eigen::Infinity>() <= 1e-9);
    worst_x = std::max(worst_x, (p.x - x_ref).lpNorm<Eigen::Infinity>());
    for (std::size_t k = 0; k < 2; ++k) {
      BOOST_TEST(std::abs(p.multipliers[k].mu - mu_ref[k]) <= 1e-8);
      worst_mu = std::max(worst_mu, std::abs(p.multipliers[k].mu - mu_ref[k]));
    }
    BOOST_TEST(p.impacts == 1);
    BOOST_TEST(p.stable == (std::abs(mu_ref[0]) < 1.0));
  }
  BOOST_TEST_MESSAGE("largest state error " << worst_x << ", multiplier error " << worst_mu);
}

BOOST_AUTO_TEST_CASE(period_doubling_point_matches_the_closed_form_condition) {
  const auto o = oscillatorOptions("omega", 2.5, 2.58);
  const auto r =
      analysis::continuePeriodicOrbit(core::impactOscillatorExample(), transientGuess(o), o);
  const auto* pd = firstEvent(r.branches[0], analysis::ContinuationEvent::PeriodDoubling);
  BOOST_REQUIRE(pd != nullptr);
  BOOST_TEST(r.specialPoints().size() == 1u);
  // The closed-form condition det(S H(T) + I) = 0 by bisection in omega on [2.55, 2.56] (the
  // bracket of tests/analysis/test_periodic_orbit.cpp).
  Eigen::Vector2d tv(-1.295, 0.40);
  double a = 2.55, b = 2.56;
  Eigen::Vector2d tva = tv, tvb = tv;
  double fa = pdCondition(a, tva);
  const double fb = pdCondition(b, tvb);
  BOOST_REQUIRE(fa * fb < 0.0);
  for (int it = 0; it < 60 && b - a > 1e-14; ++it) {
    const double m = 0.5 * (a + b);
    Eigen::Vector2d tvm = tva;
    const double fm = pdCondition(m, tvm);
    if ((fm > 0.0) == (fa > 0.0)) {
      a = m;
      fa = fm;
      tva = tvm;
    } else {
      b = m;
    }
  }
  const double omega_pd = 0.5 * (a + b);
  BOOST_TEST_MESSAGE("PD by continuation at omega = " << std::setprecision(15) << pd->parameter
                                                      << ", closed form " << omega_pd);
  BOOST_TEST(std::abs(pd->parameter - omega_pd) <= 1e-8);
  // A real multiplier at -1 there, the other inside.
  BOOST_TEST(pd->multipliers[0].real);
  BOOST_TEST(std::abs(pd->multipliers[0].mu.real() + 1.0) <= 1e-7);
  BOOST_TEST(pd->multipliers[1].modulus < 1.0);
}

BOOST_AUTO_TEST_CASE(branch_switching_gives_a_genuine_period_two_orbit) {
  auto o = oscillatorOptions("omega", 2.5, 2.6);
  o.switch_branches = true;
  o.max_period_multiple = 2;
  const auto r =
      analysis::continuePeriodicOrbit(core::impactOscillatorExample(), transientGuess(o), o);
  BOOST_REQUIRE(r.branches.size() == 2u);
  const auto& b = r.branches[1];
  BOOST_TEST(b.period_multiple == 2);
  BOOST_TEST(b.parent == 0);
  const auto& pd = r.branches[0].points[static_cast<std::size_t>(b.parent_point)];
  BOOST_TEST((pd.event == analysis::ContinuationEvent::PeriodDoubling));
  BOOST_REQUIRE(b.points.size() >= 4u);
  int far = 0;
  for (const auto& p : b.points) {
    const core::LinearLagrangianSystem sys =
        analysis::systemAtParameter(o.parameter, core::impactOscillatorExample(), p.parameter);
    analysis::PoincareMapOptions two;
    two.period_multiple = 2;
    const analysis::StroboscopicMap P1(sys, {}), P2(sys, two);
    BOOST_TEST_INFO("omega = " << p.parameter);
    BOOST_TEST((P2(p.x) - p.x).lpNorm<Eigen::Infinity>() <= 1e-10);
    BOOST_TEST(p.impacts == 2);
    // Away from the PD point the orbit is no period-1 orbit: P_1(x) != x.
    if (p.parameter > pd.parameter + 0.01) {
      ++far;
      BOOST_TEST((P1(p.x) - p.x).lpNorm<Eigen::Infinity>() > 1e-2);
    }
  }
  BOOST_TEST(far >= 2);
  // Stable from the PD of the period-1 orbit on (a supercritical period doubling), up to its
  // own period doubling near omega = 2.6047.
  BOOST_TEST(b.points[1].stable);
  BOOST_TEST(b.points.front().parameter > pd.parameter);
}

BOOST_AUTO_TEST_CASE(a_fold_is_a_fold) {
  // The period-2 branch born at omega ~ 2.5558 turns back at omega ~ 2.884.
  auto o = oscillatorOptions("omega", 2.5, 2.95);
  o.switch_branches = true;
  o.max_period_multiple = 2;
  o.max_points = 40;
  const auto r =
      analysis::continuePeriodicOrbit(core::impactOscillatorExample(), transientGuess(o), o);
  BOOST_REQUIRE(r.branches.size() == 2u);
  const auto& b = r.branches[1];
  const auto* lp = firstEvent(b, analysis::ContinuationEvent::Fold);
  BOOST_REQUIRE(lp != nullptr);
  BOOST_TEST_MESSAGE("fold at omega = " << std::setprecision(12) << lp->parameter << ": "
                                        << lp->detail);
  const auto i = static_cast<std::size_t>(lp->index);
  BOOST_REQUIRE(i >= 1u);
  BOOST_REQUIRE(i + 1 < b.points.size());
  const auto& before = b.points[i - 1];
  const auto& after = b.points[i + 1];
  // The branch turns: omega rises to the fold and falls after it; dp/ds changes sign.
  BOOST_TEST(before.parameter < lp->parameter);
  BOOST_TEST(after.parameter < lp->parameter);
  BOOST_TEST(before.tangent(2) > 0.0);
  BOOST_TEST(after.tangent(2) < 0.0);
  BOOST_TEST(std::abs(lp->tangent(2)) <= 1e-6);
  // A real multiplier crosses +1 there: the one nearest 1 is below it on one side, above it on
  // the other, and at 1 at the fold.
  auto nearestOne = [](const analysis::ContinuationPoint& p) {
    double best = p.multipliers[0].mu.real();
    for (const auto& mu : p.multipliers)
      if (mu.real && std::abs(mu.mu.real() - 1.0) < std::abs(best - 1.0)) best = mu.mu.real();
    return best;
  };
  BOOST_TEST((nearestOne(before) - 1.0) * (nearestOne(after) - 1.0) < 0.0);
  BOOST_TEST(std::abs(nearestOne(*lp) - 1.0) <= 1e-6);
  // The fold is a period-2 orbit (P_2(x) = x) with one impact per forcing period.
  const core::LinearLagrangianSystem sys =
      analysis::systemAtParameter(o.parameter, core::impactOscillatorExample(), lp->parameter);
  analysis::PoincareMapOptions two;
  two.period_multiple = 2;
  const analysis::StroboscopicMap P2(sys, two);
  BOOST_TEST((P2(lp->x) - lp->x).lpNorm<Eigen::Infinity>() <= 1e-10);
  // No point of the branch lies beyond the fold.
  for (const auto& p : b.points) BOOST_TEST(p.parameter <= lp->parameter + 1e-12);
}

BOOST_AUTO_TEST_CASE(grazing_from_the_free_side_stops_at_the_grazing_point) {
  // Without impacts the orbit is the particular solution of amplitude R (closed form): moving
  // the stop g_r down from 0.25 the free orbit touches it at g_r = R, where the branch must end
  // (below R the free orbit would penetrate the stop).
  core::ImpactOscillatorParameters par;
  const Oscillator free_o(par);
  const double R = std::hypot(free_o.A, free_o.B);
  const auto o = oscillatorOptions("gap[0]", 0.25, 0.1);
  const auto r =
      analysis::continuePeriodicOrbit(core::impactOscillatorExample(), free_o.particular(0.0), o);
  BOOST_REQUIRE(r.branches.size() == 1u);
  const auto& b = r.branches[0];
  BOOST_TEST_MESSAGE(b.stop_reason << "; " << b.points.back().detail);
  BOOST_TEST((b.points.back().event == analysis::ContinuationEvent::Grazing));
  BOOST_TEST(b.stop_reason.find("grazing") != std::string::npos);
  const auto& g = b.points.back();
  BOOST_TEST_MESSAGE("grazing at g_r = " << std::setprecision(15) << g.parameter << ", R = " << R);
  BOOST_TEST(std::abs(g.parameter - R) <= 1e-8);
  BOOST_TEST(g.grazing_measure <= 1e-6);  // the flight's minimum gap / gap scale
  BOOST_TEST(g.impacts == 0);
  for (const auto& p : b.points) {
    BOOST_TEST(p.parameter >= R - 1e-12);  // never into a penetrating orbit
    BOOST_TEST(p.impacts == 0);
    BOOST_TEST((p.x - free_o.particular(0.0)).lpNorm<Eigen::Infinity>() <= 1e-9);
  }
}

BOOST_AUTO_TEST_CASE(grazing_from_the_impacting_side_is_located_to_1e_8) {
  // Moving the stop out from 0.05 the impact velocity v of the period-1 orbit falls to 0 as g_r
  // approaches R. Closed form: at v = 0 the periodicity conditions of the closed form,
  // H(T) [(g_r, 0) - x_p(tau)] = (g_r, 0) - x_p(tau) with H(T) - I regular, give
  // x_p(tau) = (g_r, 0): the grazing orbit is the free particular solution touching the stop, at
  // g_r = R = |(A, B)|. The branch ends there with a grazing event located from the impacting
  // side (orbits of measure > 0 only) to 1e-8 in g_r, its state the free orbit's at t = 0, and
  // no point of it on the free side.
  core::ImpactOscillatorParameters par;
  const Oscillator free_o(par);
  const double R = std::hypot(free_o.A, free_o.B);
  const auto o = oscillatorOptions("gap[0]", 0.05, 0.3);
  const auto r =
      analysis::continuePeriodicOrbit(core::impactOscillatorExample(), transientGuess(o), o);
  const auto& b = r.branches[0];
  BOOST_TEST_MESSAGE(b.stop_reason << "; " << b.points.back().detail);
  const auto& g = b.points.back();
  BOOST_TEST((g.event == analysis::ContinuationEvent::Grazing));
  BOOST_TEST(g.grazing_measure <= 1e-9);  // the located grazing orbit's gap / gap scale
  BOOST_TEST(g.impacts == 1);
  BOOST_TEST_MESSAGE("grazing at g_r = "
                     << std::setprecision(15) << g.parameter << ", R = " << R << ", state error "
                     << (g.x - free_o.particular(0.0)).lpNorm<Eigen::Infinity>());
  BOOST_TEST(std::abs(g.parameter - R) <= 1e-8);
  // The state: x(m) is as smooth as p(m) and extrapolated alike; |dx/dg_r| ~ 1 on the branch.
  BOOST_TEST((g.x - free_o.particular(0.0)).lpNorm<Eigen::Infinity>() <= 1e-8);
  for (std::size_t i = 0; i + 1 < b.points.size(); ++i) {
    BOOST_TEST(b.points[i].parameter < R);  // every orbit computed impacts: never beyond R
    BOOST_TEST(b.points[i].grazing_measure > 0.0);
  }
  // The period doubling on the way (g_r ~ 0.078) is found too.
  BOOST_TEST(firstEvent(b, analysis::ContinuationEvent::PeriodDoubling) != nullptr);
}

BOOST_AUTO_TEST_CASE(grazing_in_omega_is_located_to_1e_8_from_both_sides) {
  // Closed form: without impacts the orbit is the free periodic response of the linear
  // oscillator, of amplitude R(omega) = F / sqrt((k - m omega^2)^2 + (c omega)^2) about its
  // equilibrium q = 0; the stop is at q = g_r, so the free orbit touches it (grazes, at zero
  // velocity) where R(omega) = g_r. Above the resonance R falls with omega: impacting orbits
  // below omega_g, free ones above. omega_g by TOMS 748 on [2, 10] (R(2) = 0.33 and R(10) = 0.010
  // bracket g_r = 0.05).
  const core::ImpactOscillatorParameters par;
  auto amplitudeMinusGap = [&par](double w) {
    const double a = par.k - par.m * w * w, b = par.c * w;
    return par.F / std::sqrt(a * a + b * b) - par.g_r;
  };
  boost::uintmax_t iterations = 200;
  const auto root = boost::math::tools::toms748_solve(
      amplitudeMinusGap, 2.0, 10.0, [](double a, double b) { return std::abs(b - a) <= 1e-15; },
      iterations);
  const double omega_g = 0.5 * (root.first + root.second);
  core::ImpactOscillatorParameters at_g = par;
  at_g.omega = omega_g;
  const Eigen::Vector2d x_g = Oscillator(at_g).particular(0.0);  // the grazing orbit at t = 0
  BOOST_TEST_MESSAGE("closed-form grazing at omega = " << std::setprecision(15) << omega_g);

  // From the impacting side: omega from 4.5 up. Near grazing the transient settles slowly and
  // Newton's basin is small, so the first orbit is shot from the closed form's state.
  {
    core::ImpactOscillatorParameters p45 = par;
    p45.omega = 4.5;
    const Oscillator osc(p45);
    const Eigen::Vector2d tv = osc.solve(Eigen::Vector2d(0.69, 1.8e-3));
    BOOST_REQUIRE(osc.residual(tv(0), tv(1)).norm() <= 1e-13);
    auto o = oscillatorOptions("omega", 4.5, 4.7);
    o.max_points = 2000;  // the corrector's steps shrink near grazing (the map's 1 / v terms)
    o.orbit.samples_per_period = 200;
    const auto r = analysis::continuePeriodicOrbit(core::impactOscillatorExample(),
                                                   osc.stateAtZero(tv(0), tv(1)), o);
    const auto& b = r.branches[0];
    const auto& g = b.points.back();
    BOOST_TEST_MESSAGE(b.points.size() << " points; " << b.stop_reason << "; " << g.detail);
    BOOST_TEST((g.event == analysis::ContinuationEvent::Grazing));
    BOOST_TEST(g.impacts == 1);  // the branch's impact, at velocity 0 at the graze point
    BOOST_TEST_MESSAGE("from below: omega = " << std::setprecision(15) << g.parameter << ", "
                                              << g.parameter - omega_g << " from the closed form");
    BOOST_TEST(std::abs(g.parameter - omega_g) <= 1e-8);
    BOOST_TEST((g.x - x_g).lpNorm<Eigen::Infinity>() <= 1e-8);
    BOOST_TEST(g.grazing_measure <= 1e-9);  // the located orbit's gap / gap scale
    for (std::size_t i = 0; i + 1 < b.points.size(); ++i) {
      BOOST_TEST(b.points[i].parameter < omega_g);  // every computed orbit impacts
      BOOST_TEST(b.points[i].impacts == 1);
    }
  }
  // From the free side: omega from 4.8 down, from the free orbit.
  {
    core::ImpactOscillatorParameters p48 = par;
    p48.omega = 4.8;
    auto o = oscillatorOptions("omega", 4.8, 4.4);
    o.orbit.samples_per_period = 200;
    const auto r = analysis::continuePeriodicOrbit(core::impactOscillatorExample(),
                                                   Oscillator(p48).particular(0.0), o);
    const auto& b = r.branches[0];
    const auto& g = b.points.back();
    BOOST_TEST_MESSAGE(b.points.size() << " points; " << b.stop_reason << "; " << g.detail);
    BOOST_TEST((g.event == analysis::ContinuationEvent::Grazing));
    BOOST_TEST(g.impacts == 0);
    BOOST_TEST_MESSAGE("from above: omega = " << std::setprecision(15) << g.parameter << ", "
                                              << g.parameter - omega_g << " from the closed form");
    BOOST_TEST(std::abs(g.parameter - omega_g) <= 1e-8);
    BOOST_TEST((g.x - x_g).lpNorm<Eigen::Infinity>() <= 1e-8);
    BOOST_TEST(g.grazing_measure <= 1e-9);
    for (const auto& p : b.points) {
      BOOST_TEST(p.parameter >= omega_g - 1e-12);  // never a penetrating orbit
      BOOST_TEST(p.impacts == 0);
    }
  }
}

// The double mass's period-3 orbit at omega = 3.5 (from a 2000-period transient) continued to
// `to` (docs/periodic.md, "The double mass (Example 1) and the beam in omega").
namespace {
analysis::ContinuationResult doubleMassPeriodThree(double to, analysis::ContinuationOptions& o) {
  o = oscillatorOptions("omega", 3.5, to);
  o.orbit.map.period_multiple = 3;
  o.orbit.samples_per_period = 100;
  const core::SystemDescription dm = core::exampleByName("double-mass");
  const core::LinearLagrangianSystem sys35 = analysis::systemAtParameter(o.parameter, dm, 3.5);
  analysis::PoincareMapOptions three;
  three.period_multiple = 3;
  const analysis::StroboscopicMap map35(sys35, three);
  Eigen::VectorXd x0(4);
  x0 << dm.master->q0, dm.master->u0;
  return analysis::continuePeriodicOrbit(dm, analysis::stroboscopicTransient(map35, x0, 2000), o);
}
}  // namespace

BOOST_AUTO_TEST_CASE(simultaneous_impacts_are_not_called_grazing) {
  // The double mass's stable period-3 orbit at omega = 3.5 (docs/periodic.md), continued up: near
  // omega = 3.5653 two impacts of its period, on contacts 0 and 1, coincide and swap order. No
  // impact velocity or flight gap is near 0 there, so it is no grazing: the point is reported as
  // simultaneous impacts (SI) and the branch goes on.
  analysis::ContinuationOptions o;
  const auto r = doubleMassPeriodThree(3.6, o);
  const core::SystemDescription dm = core::exampleByName("double-mass");
  analysis::PoincareMapOptions three;
  three.period_multiple = 3;
  const auto& b = r.branches[0];
  BOOST_TEST_MESSAGE(b.points.size() << " points: " << b.stop_reason);
  const auto* si = firstEvent(b, analysis::ContinuationEvent::SimultaneousImpacts);
  BOOST_REQUIRE(si != nullptr);
  BOOST_TEST_MESSAGE("SI at omega = " << std::setprecision(12) << si->parameter << ": "
                                      << si->detail);
  BOOST_TEST(std::abs(si->parameter - 3.56533) <= 1e-4);
  BOOST_TEST(firstEvent(b, analysis::ContinuationEvent::Grazing) == nullptr);
  BOOST_TEST(si->grazing_measure > 0.1);
  // The branch goes on past it to the bound.
  BOOST_TEST(b.stop_reason.find("bound") != std::string::npos);
  BOOST_TEST(std::abs(b.points.back().parameter - 3.6) <= 1e-10);
  // Independently, by shooting on either side (from the branch's points nearest the SI point):
  // the same two impacts in opposite orders, both far from grazing, and orbits close to each
  // other (the orbit is continuous through the swap).
  const auto i = static_cast<std::size_t>(si->index);
  BOOST_REQUIRE(i >= 1u);
  BOOST_REQUIRE(i + 1 < b.points.size());
  auto orderAt = [&](const analysis::ContinuationPoint& near, double omega, Eigen::VectorXd& x) {
    const core::LinearLagrangianSystem sys = analysis::systemAtParameter(o.parameter, dm, omega);
    const analysis::StroboscopicMap map(sys, three);
    const auto orbit = analysis::findPeriodicOrbit(map, near.x, o.orbit);
    x = orbit.x0;
    std::vector<int> contacts;
    for (const auto& e : orbit.events) {
      BOOST_TEST(std::abs(e.gamma_minus) > 0.1 * orbit.velocity_scale);
      contacts.push_back(e.contact);
    }
    return contacts;
  };
  Eigen::VectorXd below, above;
  const double d = 1e-5;
  const auto before = orderAt(b.points[i - 1], si->parameter - d, below);
  const auto after = orderAt(b.points[i + 1], si->parameter + d, above);
  BOOST_REQUIRE(before.size() == after.size());
  int differing = 0;
  for (std::size_t j = 0; j < before.size(); ++j) differing += before[j] != after[j] ? 1 : 0;
  BOOST_TEST(differing == 2);  // one adjacent pair swapped
  BOOST_TEST(std::is_permutation(before.begin(), before.end(), after.begin()));
  BOOST_TEST((below - above).lpNorm<Eigen::Infinity>() <= 1e3 * d);
}

BOOST_AUTO_TEST_CASE(a_new_impact_on_an_impacting_contact_is_located) {
  // Past its SI point the double mass's period-3 branch runs on to omega ~ 4.19985, where a
  // flight of the first mass between its impacts reaches its stop: a new impact appears on a
  // contact that already impacts. Located from the branch's side (the new impact cannot be
  // removed alone); checked by shooting: 1e-6 before it the orbit has the branch's events and a
  // positive flight gap there, 1e-6 past it no orbit of the branch's sequence with a positive
  // flight gap exists near it.
  analysis::ContinuationOptions o;
  const auto r = doubleMassPeriodThree(4.3, o);
  const auto& b = r.branches[0];
  const auto& g = b.points.back();
  BOOST_TEST_MESSAGE(b.stop_reason << "; " << g.detail);
  BOOST_REQUIRE((g.event == analysis::ContinuationEvent::Grazing));
  BOOST_TEST(g.grazing_measure <= 1e-9);
  BOOST_TEST(std::abs(g.parameter - 4.19985) <= 1e-4);
  const core::SystemDescription dm = core::exampleByName("double-mass");
  analysis::PeriodicOrbitOptions tight = o.orbit;
  tight.grazing_gap_tolerance = 1e-12;
  auto shoot = [&](double omega) {
    const core::LinearLagrangianSystem sys = analysis::systemAtParameter(o.parameter, dm, omega);
    const analysis::StroboscopicMap map(sys, tight.map);
    return analysis::findPeriodicOrbit(map, g.x, tight);
  };
  const auto before = shoot(g.parameter - 1e-6 * (g.tangent(4) > 0.0 ? 1.0 : -1.0));
  BOOST_TEST(before.min_flight_gap(0) > 0.0);
  BOOST_TEST(static_cast<int>(before.events.size()) == g.impacts);
  bool same_sequence_beyond = false;
  try {
    const auto after = shoot(g.parameter + 1e-6 * (g.tangent(4) > 0.0 ? 1.0 : -1.0));
    same_sequence_beyond =
        static_cast<int>(after.events.size()) == g.impacts && after.min_flight_gap(0) > 0.0;
  } catch (const analysis::PeriodicOrbitError& e) {
    BOOST_TEST_MESSAGE("past the grazing: " << e.what());
  }
  BOOST_TEST(!same_sequence_beyond);
}

BOOST_AUTO_TEST_CASE(the_beams_period_one_orbit_continued_in_omega) {
  // The beam example (3 modes, one support): its period-1 orbit at omega = 9.5 (unstable, from
  // a 300-period transient) continued down to 8.85 through its Neimark-Sacker point near 8.9234
  // (docs/periodic.md). Checked independently of the continuation's tangent: every point is a
  // fixed point of the plain map (a run without tangent), and at the NS point the monodromy by
  // central differences of that map has a complex pair on the unit circle.
  auto o = oscillatorOptions("omega", 9.5, 8.85);
  o.orbit.samples_per_period = 100;
  const core::SystemDescription beam = core::exampleByName("beam");
  const core::LinearLagrangianSystem sys95 = analysis::systemAtParameter(o.parameter, beam, 9.5);
  const analysis::StroboscopicMap map95(sys95, {});
  Eigen::VectorXd x0(2 * beam.dofs());
  x0 << beam.master->q0, beam.master->u0;
  const auto r =
      analysis::continuePeriodicOrbit(beam, analysis::stroboscopicTransient(map95, x0, 300), o);
  const auto& b = r.branches[0];
  BOOST_TEST_MESSAGE(b.points.size() << " points: " << b.stop_reason);
  BOOST_TEST(b.stop_reason.find("bound") != std::string::npos);
  const auto* ns = firstEvent(b, analysis::ContinuationEvent::NeimarkSacker);
  BOOST_REQUIRE(ns != nullptr);
  BOOST_TEST_MESSAGE("NS at omega = " << std::setprecision(12) << ns->parameter);
  BOOST_TEST(std::abs(ns->parameter - 8.92338) <= 1e-4);
  for (const auto& p : b.points) {
    const core::LinearLagrangianSystem sys =
        analysis::systemAtParameter(o.parameter, beam, p.parameter);
    const analysis::StroboscopicMap map(sys, {});
    BOOST_TEST_INFO("omega = " << p.parameter);
    BOOST_TEST((map(p.x) - p.x).lpNorm<Eigen::Infinity>() <= 1e-9);
    BOOST_TEST(p.impacts == 1);
    // Unstable above the NS point, stable below it.
    if (std::abs(p.parameter - ns->parameter) > 1e-6)
      BOOST_TEST(p.stable == (p.parameter < ns->parameter));
  }
  const core::LinearLagrangianSystem sys =
      analysis::systemAtParameter(o.parameter, beam, ns->parameter);
  const analysis::StroboscopicMap map(sys, {});
  const Eigen::Index n = ns->x.size();
  Eigen::MatrixXd D(n, n);
  const double h = 1e-6;  // central differences: truncation ~h^2, round-off ~1e-16 / h
  for (Eigen::Index j = 0; j < n; ++j) {
    Eigen::VectorXd xp = ns->x, xm = ns->x;
    xp(j) += h;
    xm(j) -= h;
    D.col(j) = (map(xp) - map(xm)) / (2.0 * h);
  }
  const Eigen::VectorXcd mu = Eigen::EigenSolver<Eigen::MatrixXd>(D).eigenvalues();
  double closest = 1.0;
  for (Eigen::Index j = 0; j < mu.size(); ++j)
    if (std::abs(mu(j).imag()) > 1e-3) closest = std::min(closest, std::abs(std::abs(mu(j)) - 1.0));
  BOOST_TEST_MESSAGE("finite-difference monodromy: |mu| of its complex pair within " << closest
                                                                                     << " of 1");
  BOOST_TEST(closest <= 1e-5);
}

BOOST_AUTO_TEST_CASE(the_callback_interrupts_and_options_are_checked) {
  auto o = oscillatorOptions("omega", 2.5, 2.6);
  int calls = 0;
  o.on_point = [&](const analysis::ContinuationPoint&) { return ++calls < 3; };
  const auto r =
      analysis::continuePeriodicOrbit(core::impactOscillatorExample(), transientGuess(o), o);
  BOOST_TEST(r.interrupted);
  BOOST_TEST(calls == 3);
  BOOST_TEST(r.branches[0].points.size() == 3u);
  auto field = [](auto change) {
    auto c = oscillatorOptions("omega", 2.5, 2.6);
    change(c);
    try {
      analysis::validateContinuationOptions(c);
    } catch (const laws::InputError& e) {
      return e.field();
    }
    return std::string("(none)");
  };
  BOOST_TEST(field([](auto& c) { c.from = -1.0; }) == "continuation.from");
  BOOST_TEST(field([](auto& c) { c.to = 2.5; }) == "continuation.to");
  BOOST_TEST(field([](auto& c) { c.initial_step = 1.0; }) ==
             "continuation.min_step, continuation.initial_step, continuation.max_step");
  BOOST_TEST(field([](auto& c) { c.max_points = 1; }) == "continuation.max_points");
  BOOST_TEST(field([](auto& c) { c.shrink = 1.0; }) == "continuation.shrink");
  BOOST_TEST(field([](auto& c) { c.location_tolerance = 0.0; }) ==
             "continuation.location_tolerance");
  BOOST_TEST(field([](auto& c) { c.orbit.map.period_multiple = 0; }) == "poincare.period_multiple");
  auto r2 = oscillatorOptions("omega", 2.5, 2.6);
  try {
    (void)analysis::continuePeriodicOrbit(core::impactOscillatorExample(), Eigen::Vector3d::Zero(),
                                          r2);
    BOOST_FAIL("accepted");
  } catch (const laws::InputError& e) {
    BOOST_TEST(e.field() == "continuation.x0");
  }
}
