#define BOOST_TEST_MODULE core.cvode_integrator
#include <boost/test/unit_test.hpp>

#include <atomic>
#include <cmath>
#include <numbers>
#include <unsupported/Eigen/MatrixFunctions>

#include "impactkit/core/integrators/cvode_integrator.hpp"

using namespace impactkit::core;

namespace {
// y'' = -y as (y, y'): y = cos t from (1, 0).
CvodeIntegrator oscillator(IntegrationMethod method) {
  IntegratorOptions o;
  o.method = method;
  return CvodeIntegrator(
      2, 1, o,
      [](double, const Eigen::Ref<const Eigen::VectorXd>& y, Eigen::Ref<Eigen::VectorXd> yd) {
        yd(0) = y(1);
        yd(1) = -y(0);
      },
      [](double, const Eigen::Ref<const Eigen::VectorXd>& y, Eigen::Ref<Eigen::VectorXd> r) {
        r(0) = y(0);
      });
}
}  // namespace

BOOST_AUTO_TEST_CASE(both_methods_integrate_the_oscillator_and_find_its_root) {
  for (auto method : {IntegrationMethod::Adams, IntegrationMethod::Bdf}) {
    auto integ = oscillator(method);
    integ.reinit(0.0, Eigen::Vector2d(1.0, 0.0));
    Eigen::VectorXd y(2);
    double t = 0.0;
    BOOST_TEST((integ.advance(10.0, t, y) == CvodeIntegrator::Status::Root));
    BOOST_TEST(std::abs(t - std::numbers::pi / 2) < 1e-8);
    BOOST_TEST(integ.rootsFound()[0] == -1);
    BOOST_TEST(std::abs(y(1) + 1.0) < 1e-8);  // y' = -sin t = -1 there
    BOOST_TEST((integ.advance(10.0, t, y) == CvodeIntegrator::Status::Root));  // the next one
    BOOST_TEST(std::abs(t - 3 * std::numbers::pi / 2) < 1e-8);
  }
}

BOOST_AUTO_TEST_CASE(output_stop_time_reinit_and_counters) {
  auto integ = oscillator(IntegrationMethod::Adams);
  integ.reinit(0.0, Eigen::Vector2d(1.0, 0.0));
  integ.setRootDirections({+1});  // only increasing crossings: the first is at 3 pi / 2
  Eigen::VectorXd y(2);
  double t = 0.0;
  BOOST_TEST((integ.advance(1.0, t, y) == CvodeIntegrator::Status::ReachedOutput));
  BOOST_TEST(std::abs(y(0) - std::cos(1.0)) < 1e-8);
  integ.setStopTime(2.0);
  BOOST_TEST((integ.advance(3.0, t, y) == CvodeIntegrator::Status::StopTime));
  BOOST_TEST(t == 2.0);
  BOOST_TEST(std::abs(y(0) - std::cos(2.0)) < 1e-8);
  BOOST_TEST((integ.advance(10.0, t, y) == CvodeIntegrator::Status::Root));
  BOOST_TEST(std::abs(t - 1.5 * std::numbers::pi) < 1e-8);
  const long steps_before = integ.statistics().steps;
  integ.reinit(t, Eigen::Vector2d(0.0, 2.0));  // a jump: y = 2 sin(t - t0)
  const double t0 = t;
  BOOST_TEST((integ.advance(t0 + 1.0, t, y) == CvodeIntegrator::Status::ReachedOutput));
  BOOST_TEST(std::abs(y(0) - 2.0 * std::sin(1.0)) < 1e-8);
  const auto s = integ.statistics();
  BOOST_TEST(s.reinitialisations == 1);
  BOOST_TEST(s.steps > steps_before);  // counters survive CVodeReInit
  BOOST_TEST(s.rhs_evaluations >= s.steps);
}

namespace {
// A stiff linear system y' = A y (a damped oscillator beside a fast decay), closed form by
// Eigen's matrix exponential: the independent reference for the constant-Jacobian path.
Eigen::Matrix3d stiffMatrix() {
  Eigen::Matrix3d A;
  A << 0.0, 1.0, 0.0, -4.0, -0.2, 1.0, 0.0, 0.0, -1000.0;
  return A;
}
}  // namespace

// setJacobian: CVODE copies the given constant Jacobian instead of difference quotients; the
// solution is the same closed form (within the integrator's tolerance) and the counters say the
// Jacobian was evaluated.
BOOST_AUTO_TEST_CASE(a_constant_jacobian_gives_the_closed_form) {
  const Eigen::MatrixXd A = stiffMatrix();
  const Eigen::Vector3d y0(1.0, 0.0, 1.0);
  const double t_end = 2.0;
  const Eigen::Vector3d exact = (Eigen::Matrix3d(A * t_end)).exp() * y0;
  for (const bool given : {false, true}) {
    IntegratorOptions o;
    CvodeIntegrator integ(
        3, 0, o,
        [&A](double, const Eigen::Ref<const Eigen::VectorXd>& y, Eigen::Ref<Eigen::VectorXd> yd) {
          yd.noalias() = A * y;
        },
        [](double, const Eigen::Ref<const Eigen::VectorXd>&, Eigen::Ref<Eigen::VectorXd>) {});
    if (given) integ.setJacobian(&A);
    integ.reinit(0.0, y0);
    Eigen::VectorXd y(3);
    double t = 0.0;
    BOOST_TEST((integ.advance(t_end, t, y) == CvodeIntegrator::Status::ReachedOutput));
    // rtol 1e-10 (the default) over a few hundred steps: 1e-8 of the solution's scale.
    BOOST_TEST((y - exact).cwiseAbs().maxCoeff() < 1e-8,
               "given " << given << ": " << y.transpose());
    BOOST_TEST(integ.statistics().jacobian_evaluations > 0);
  }
  const Eigen::MatrixXd wrong(3, 3);
  auto osc = oscillator(IntegrationMethod::Bdf);  // 2 states: a 3 x 3 Jacobian is refused
  BOOST_CHECK_THROW(osc.setJacobian(&wrong), std::invalid_argument);
}

// setStopFlag: a flag set before (or during) a CVode call ends it at the next callback with
// RunStopped, not an IntegratorError.
BOOST_AUTO_TEST_CASE(the_stop_flag_ends_a_cvode_call_with_run_stopped) {
  std::atomic<bool> stop{false};
  long calls = 0;
  IntegratorOptions o;
  CvodeIntegrator integ(
      2, 0, o,
      [&](double, const Eigen::Ref<const Eigen::VectorXd>& y, Eigen::Ref<Eigen::VectorXd> yd) {
        if (++calls == 50) stop.store(true);  // "a signal" in the middle of the call
        yd(0) = y(1);
        yd(1) = -y(0);
      },
      [](double, const Eigen::Ref<const Eigen::VectorXd>&, Eigen::Ref<Eigen::VectorXd>) {});
  integ.setStopFlag(&stop);
  integ.reinit(0.0, Eigen::Vector2d(1.0, 0.0));
  Eigen::VectorXd y(2);
  double t = 0.0;
  BOOST_CHECK_THROW(integ.advance(1e6, t, y), RunStopped);
  BOOST_TEST(calls == 50, "no right-hand side after the flag");
}
