#define BOOST_TEST_MODULE core.tangent_oscillator
#include <boost/test/unit_test.hpp>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <complex>
#include <numbers>

#include "impactkit/core/engine/master_simulation.hpp"
#include "impactkit/core/examples/examples.hpp"
#include "impactkit/core/tangent/tangent_propagator.hpp"

using namespace impactkit;

namespace {

// The period-1 orbit of the impact oscillator m q'' + c q' + k q = F cos(omega t) with the stop
// at q = g_r (g = g_r - q) and Newton restitution e, by hand:
//  - free flight: x = x_p + x_h with the T-periodic particular solution
//    x_p = (A cos wt + B sin wt, w (B cos wt - A sin wt)), (k - m w^2) A + c w B = F,
//    (k - m w^2) B - c w A = 0, and the homogeneous part x_h(s) = H(s) x_h(0) with the damped
//    oscillator's closed-form transition H (alpha = c / 2m, w_d = sqrt(k/m - alpha^2));
//  - periodicity: after the impact at phase tau with velocity v > 0 the state is (g_r, -e v),
//    one period T later it is (g_r, v) again: H(T) [(g_r, -e v) - x_p(tau)] = (g_r, v) - x_p(tau),
//    two scalar equations in (tau, v), solved by Newton below;
//  - monodromy from just after an impact: S H(T), with the saltation matrix of (T1),
//    h = g_r - q, hdot = -v, R_x = diag(1, -e), a-+ = (F cos w tau - c u-+ - k g_r) / m:
//    S = [-e 0; (a+ + e a-) / v  -e].
struct Oscillator {
  core::ImpactOscillatorParameters p;
  double T = 0.0, A = 0.0, B = 0.0, alpha = 0.0, wd = 0.0, wn2 = 0.0;

  explicit Oscillator(const core::ImpactOscillatorParameters& par) : p(par) {
    T = 2.0 * std::numbers::pi / p.omega;
    const double a = p.k - p.m * p.omega * p.omega, b = p.c * p.omega;
    A = p.F * a / (a * a + b * b);
    B = p.F * b / (a * a + b * b);
    alpha = p.c / (2.0 * p.m);
    wn2 = p.k / p.m;
    wd = std::sqrt(wn2 - alpha * alpha);
  }
  [[nodiscard]] Eigen::Vector2d particular(double t) const {
    const double w = p.omega;
    return {A * std::cos(w * t) + B * std::sin(w * t),
            w * (B * std::cos(w * t) - A * std::sin(w * t))};
  }
  [[nodiscard]] Eigen::Matrix2d H(double s) const {
    const double ex = std::exp(-alpha * s), cs = std::cos(wd * s), sn = std::sin(wd * s);
    Eigen::Matrix2d h;
    h << cs + alpha / wd * sn, sn / wd,  //
        -wn2 / wd * sn, cs - alpha / wd * sn;
    return ex * h;
  }
  [[nodiscard]] Eigen::Vector2d residual(double tau, double v) const {
    const Eigen::Vector2d xp = particular(tau);
    return H(T) * (Eigen::Vector2d(p.g_r, -p.restitution * v) - xp) -
           (Eigen::Vector2d(p.g_r, v) - xp);
  }
  [[nodiscard]] Eigen::Matrix2d saltation(double tau, double v) const {
    const double e = p.restitution;
    const double base = p.F * std::cos(p.omega * tau) - p.k * p.g_r;
    const double a_minus = (base - p.c * v) / p.m;
    const double a_plus = (base + p.c * e * v) / p.m;
    Eigen::Matrix2d S;
    S << -e, 0.0, (a_plus + e * a_minus) / v, -e;
    return S;
  }
};

// Newton on the two periodicity conditions, central-difference Jacobian of the closed form.
Eigen::Vector2d solveOrbit(const Oscillator& o, Eigen::Vector2d x) {
  for (int it = 0; it < 50; ++it) {
    const Eigen::Vector2d r = o.residual(x(0), x(1));
    if (r.norm() < 1e-15) break;
    Eigen::Matrix2d J;
    for (int j = 0; j < 2; ++j) {
      const double h = 1e-7;
      Eigen::Vector2d xp = x, xm = x;
      xp(j) += h;
      xm(j) -= h;
      J.col(j) = (o.residual(xp(0), xp(1)) - o.residual(xm(0), xm(1))) / (2.0 * h);
    }
    x -= J.partialPivLu().solve(r);
  }
  return x;
}

std::vector<std::complex<double>> sorted(const Eigen::VectorXcd& v) {
  std::vector<std::complex<double>> s(v.data(), v.data() + v.size());
  std::sort(s.begin(), s.end(), [](auto a, auto b) {
    return a.imag() != b.imag() ? a.imag() < b.imag() : a.real() < b.real();
  });
  return s;
}

}  // namespace

BOOST_AUTO_TEST_CASE(default_parameters_have_an_attracting_period_one_orbit) {
  // The documented claim of the example: from its initial state the run settles on a period-1
  // orbit with one impact per forcing period, the one of the closed form.
  const core::ImpactOscillatorParameters par;
  const Oscillator o(par);
  const core::SystemDescription d = core::impactOscillatorExample(par);
  const core::LinearLagrangianSystem sys(d);
  core::SimulationOptions opt;
  opt.integrator.kind = core::IntegratorKind::Exact;
  opt.dt_output = 10.0;
  const core::SimulationResult run = core::simulateMaster(sys, *d.master, 300.0, opt);
  std::vector<core::Event> impacts;
  for (const auto& e : run.log.events()) {
    BOOST_TEST((e.kind == core::EventKind::Impact));  // no accumulation, no persistent contact
    impacts.push_back(e);
  }
  BOOST_REQUIRE(impacts.size() > 20u);
  const core::Event& last = impacts.back();
  for (std::size_t k = impacts.size() - 10; k + 1 < impacts.size(); ++k)
    BOOST_TEST(std::abs(impacts[k + 1].t - impacts[k].t - o.T) <= 1e-9);
  const Eigen::Vector2d orbit = solveOrbit(o, {std::fmod(last.t, o.T), -last.gamma_minus});
  BOOST_TEST(o.residual(orbit(0), orbit(1)).norm() <= 1e-14);
  BOOST_TEST(std::abs(orbit(1) - (-last.gamma_minus)) <= 1e-9);
  BOOST_TEST(std::abs(std::remainder(last.t - orbit(0), o.T)) <= 1e-9);
}

BOOST_AUTO_TEST_CASE(floquet_multipliers_match_the_closed_form) {
  for (double e : {0.8, 0.5}) {
    core::ImpactOscillatorParameters par;
    par.restitution = e;
    const Oscillator o(par);
    BOOST_TEST_CONTEXT("e = " << e) {
      // The orbit: a guess from one plain run, refined on the closed form only.
      const core::SystemDescription d = core::impactOscillatorExample(par);
      const core::LinearLagrangianSystem sys(d);
      core::SimulationOptions sim;
      sim.integrator.kind = core::IntegratorKind::Exact;
      sim.dt_output = 10.0;
      const auto run = core::simulateMaster(sys, *d.master, 200.0, sim);
      const core::Event& last = run.log.events().back();
      const Eigen::Vector2d orbit = solveOrbit(o, {std::fmod(last.t, o.T), -last.gamma_minus});
      const double tau = orbit(0), v = orbit(1);
      BOOST_REQUIRE(o.residual(tau, v).norm() <= 1e-14);
      BOOST_REQUIRE(v > 0.0);
      // Closed-form monodromy from just after the impact, and its multipliers.
      const Eigen::Matrix2d monodromy = o.saltation(tau, v) * o.H(o.T);
      const auto expected = sorted(Eigen::EigenSolver<Eigen::Matrix2d>(monodromy).eigenvalues());
      // The tangent over one period from mid-flight t0 = tau + T/2 (state from the closed form).
      const double t0 = tau + 0.5 * o.T;
      const Eigen::Vector2d x_h = Eigen::Vector2d(par.g_r, -e * v) - o.particular(tau);
      const Eigen::Vector2d x0 = o.particular(t0) + o.H(0.5 * o.T) * x_h;
      const core::FundamentalMatrixResult r = core::fundamentalMatrix(sys, x0, t0, t0 + o.T);
      BOOST_TEST(r.differentiable());
      BOOST_REQUIRE(r.events.size() == 1u);
      BOOST_TEST(std::abs(r.events[0].t - (tau + o.T)) <= 1e-9);
      BOOST_TEST((r.x1 - x0).norm() <= 1e-9);  // periodic
      const auto actual = sorted(Eigen::EigenSolver<Eigen::MatrixXd>(r.Phi).eigenvalues());
      for (std::size_t k = 0; k < 2; ++k) {
        BOOST_TEST_INFO("multiplier " << k << ": " << actual[k] << " vs " << expected[k]);
        BOOST_TEST(std::abs(actual[k] - expected[k]) <= 1e-8);
      }
      BOOST_TEST_MESSAGE("e = " << e << ": multipliers " << expected[0] << ", " << expected[1]);
      // Attracting: both inside the unit circle. det = e^2 exp(-c T / m) (Liouville).
      for (const auto& mu : expected) BOOST_TEST(std::abs(mu) < 1.0);
      BOOST_TEST(std::abs(r.Phi.determinant() - e * e * std::exp(-par.c * o.T / par.m)) <= 1e-12);
    }
  }
}
