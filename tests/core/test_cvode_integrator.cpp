#define BOOST_TEST_MODULE core.cvode_integrator
#include <boost/test/unit_test.hpp>

#include <cmath>
#include <numbers>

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
