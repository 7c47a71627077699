#define BOOST_TEST_MODULE core.tangent_oscillator
#include <boost/test/unit_test.hpp>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <complex>
#include <numbers>

#include "impact_oscillator_closed_form.hpp"
#include "impactkit/core/engine/master_simulation.hpp"
#include "impactkit/core/examples/examples.hpp"
#include "impactkit/core/tangent/tangent_propagator.hpp"

using namespace impactkit;

namespace {

// The period-1 orbit of the impact oscillator by hand: the free flight in closed form, two
// periodicity equations in (tau, v), the monodromy S H(T) (tests/support/
// impact_oscillator_closed_form.hpp).
using Oscillator = impactkit::test::ImpactOscillatorClosedForm;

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
  const Eigen::Vector2d orbit = o.solve({std::fmod(last.t, o.T), -last.gamma_minus});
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
      const Eigen::Vector2d orbit = o.solve({std::fmod(last.t, o.T), -last.gamma_minus});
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
