#define BOOST_TEST_MODULE core.contact_forces
#include <boost/test/unit_test.hpp>

#include <Eigen/LU>

#include "impactkit/core/examples/examples.hpp"
#include "impactkit/core/model/contact_forces.hpp"

using namespace impactkit;

namespace {
core::SystemDescription coupled() {
  core::SystemDescription s;
  s.name = "coupled";
  s.M = Eigen::Vector3d(1.0, 2.0, 0.5).asDiagonal();
  s.K = Eigen::MatrixXd::Identity(3, 3);
  s.C = 0.1 * Eigen::MatrixXd::Identity(3, 3);
  s.W.resize(3, 2);
  s.W << 1.0, 0.0, 0.5, 1.0, 0.0, -0.3;
  s.g_r = Eigen::Vector2d(0.2, -0.1);
  s.forcing = core::HarmonicSignal(3);
  s.gap_offset = core::HarmonicSignal(2, {core::Harmonic{Eigen::Vector2d(0.01, -0.02), 2.0, 0.3}});
  s.impact_law = {laws::ImpactLawKind::Poisson, Eigen::Vector2d(0.5, 0.5)};
  return s;
}
}  // namespace

BOOST_AUTO_TEST_CASE(projections_land_on_the_constraints_and_are_M_orthogonal) {
  const core::LinearLagrangianSystem sys(coupled());
  const laws::ContactSet J{0, 1};
  const double t = 0.7;
  Eigen::VectorXd q = Eigen::Vector3d(0.3, -0.2, 0.4);
  const Eigen::VectorXd dq = core::projectPositions(sys, J, t, q);
  BOOST_TEST(sys.gap(q, t).cwiseAbs().maxCoeff() < 1e-15);
  // M-orthogonal: M dq lies in the range of W_J, i.e. dq is orthogonal (in M) to every tangent
  // direction z with W_J^T z = 0. Here the tangent space is spanned by the null vector of W^T.
  Eigen::FullPivLU<Eigen::MatrixXd> lu(sys.W().transpose());
  const Eigen::VectorXd z = lu.kernel().col(0);
  BOOST_TEST(std::abs(z.dot(sys.M() * dq)) < 1e-14);
  Eigen::VectorXd u = Eigen::Vector3d(1.0, 2.0, -1.0);
  (void)core::projectVelocities(sys, J, t, u);
  BOOST_TEST(sys.constraintVelocity(u, t).cwiseAbs().maxCoeff() < 1e-14);
}

BOOST_AUTO_TEST_CASE(acceleration_lcp_keeps_pressed_contacts_and_releases_pulled_ones) {
  // One mass m on a stop, pushed onto it by a free acceleration a0 < 0: lambda = -m a0 (by hand);
  // pulled away (a0 > 0): lambda = 0, released.
  core::SystemDescription d = core::doubleMassExample();
  const core::LinearLagrangianSystem sys(d);
  const laws::ContactSet both{0, 1};
  const auto pressed =
      core::decideClosedContacts(sys, both, Eigen::Vector2d(-3.0, 1.0), 0.0, 1e-10);
  BOOST_TEST(pressed.stuck == laws::ContactSet({0}));
  BOOST_TEST(pressed.lambda(0) == 3.0 * d.M(0, 0), boost::test_tools::tolerance(1e-14));
  BOOST_TEST(pressed.lambda(1) == 0.0);
  BOOST_TEST(std::abs(pressed.gamma_dot(0)) < 1e-14);
  BOOST_TEST(pressed.gamma_dot(1) == 1.0);
}

BOOST_AUTO_TEST_CASE(stuck_forces_hold_the_constraint_acceleration_at_zero) {
  const core::LinearLagrangianSystem sys(coupled());
  core::StuckContactForces forces;
  forces.reset(sys, laws::ContactSet{0, 1});
  const double t = 1.3;
  Eigen::VectorXd a = Eigen::Vector3d(0.4, -1.0, 2.0);
  Eigen::VectorXd lambda(2);
  forces.apply(t, a, lambda);
  Eigen::VectorXd r2;
  sys.gapOffset().secondDerivative(t, r2);
  BOOST_TEST((sys.W().transpose() * a + r2).cwiseAbs().maxCoeff() < 1e-14);
}
