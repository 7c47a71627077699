#define BOOST_TEST_MODULE core.tangent_contact
#include <boost/test/unit_test.hpp>

#include <Eigen/SVD>
#include <cmath>

#include "impactkit/core/examples/examples.hpp"
#include "impactkit/core/tangent/tangent_propagator.hpp"
#include "impactkit/laws/errors.hpp"
#include "tangent_support.hpp"

using namespace impactkit;
using namespace impactkit::test;  // tangent_support.hpp, fixtures.hpp

namespace {

// The double mass with a plastic stop under mass 1 (Newton, e = (0, 0.8)): mass 1 is caught
// by its stop (capture into persistent contact, g_1 = gamma_1 = 0) while the force presses it
// there, and released when the contact force lambda_1 comes down to zero (opening); mass 2
// keeps impacting its elastic stop in between.
core::SystemDescription plasticDoubleMass() {
  core::SystemDescription d = core::doubleMassExample();
  d.name = "double-mass-plastic-1";
  d.impact_law = {laws::ImpactLawKind::Newton, Eigen::Vector2d(0.0, 0.8)};
  return d;
}

}  // namespace

BOOST_AUTO_TEST_CASE(capture_and_opening_match_finite_differences) {
  const core::SystemDescription d = plasticDoubleMass();
  const core::LinearLagrangianSystem sys(d);
  const core::TangentOptions opt = testOptions();
  const Eigen::VectorXd x0 = initialState(d);
  // Up to t1 = 7.6: a plastic impact of mass 1 after which it leaves (t ~ 3.12), its capture
  // (t ~ 3.91), three impacts of mass 2 while mass 1 is stuck, the opening (t ~ 7.29).
  const double t1 = 7.6;
  const core::FundamentalMatrixResult r = core::fundamentalMatrix(sys, x0, 0.0, t1, opt);
  int captures = 0, openings = 0, impacts = 0;
  for (const auto& e : r.events) {
    BOOST_TEST_INFO("t = " << e.t << " " << toString(e.kind) << " "
                           << core::tangentFlagNames(e.flags));
    BOOST_TEST(e.differentiable());
    if (e.kind == core::TangentEventKind::Capture) {
      ++captures;
      BOOST_TEST(std::isinf(e.log_abs_det_S));
      BOOST_TEST(std::abs(e.det_S) <= 1e-12);  // singular: the constrained directions are lost
      // S maps onto the tangent space of {g_1 = 0, gamma_1 = 0}: W_1^T dq+ = W_1^T du+ = 0.
      BOOST_TEST(e.S.row(0).cwiseAbs().maxCoeff() <= 1e-12);
      BOOST_TEST(e.S.row(2).cwiseAbs().maxCoeff() <= 1e-12);
    }
    if (e.kind == core::TangentEventKind::Opening) {
      ++openings;
      // The vector field is continuous at lambda_1 = 0: S = I up to lambda's round-off.
      BOOST_TEST(relativeError(e.S, Eigen::MatrixXd::Identity(4, 4)) <= 1e-9);
    }
    if (e.kind == core::TangentEventKind::Impact) ++impacts;
  }
  BOOST_TEST(captures == 1);
  BOOST_TEST(openings == 1);
  BOOST_TEST(impacts >= 4);
  BOOST_TEST(r.differentiable());
  BOOST_TEST(std::isinf(r.sum_log_abs_det_S));
  // After the capture Phi has rank 2f - 2 = 2: the directions off the constraint are lost.
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(r.Phi);
  BOOST_TEST(svd.singularValues()(2) <= 1e-10 * svd.singularValues()(0));
  BOOST_TEST(svd.singularValues()(1) >= 1e-3 * svd.singularValues()(0));
  // The map is differentiable here (away from grazing): the whole Phi against central
  // differences of the plain master run, the lost directions included (FD sees zero too).
  BOOST_TEST(relativeError(r.x1, flowMap(sys, x0, t1, opt)) <= 1e-14);
  const Eigen::MatrixXd fd = finiteDifferenceJacobian(sys, x0, t1, opt, kFdStep);
  const double err = relativeError(r.Phi, fd);
  BOOST_TEST_MESSAGE("capture/opening: relative error vs FD " << err);
  BOOST_TEST(err <= kFdTolerance);
}

BOOST_AUTO_TEST_CASE(stuck_phase_alone_matches_finite_differences) {
  // From inside the persistent contact (t0 = 0 at rest on the stop, pressed by the forcing) to
  // after the opening: the constrained flow e^{A_J tau} restricted to the manifold, then the
  // opening. Perturbations along the manifold (q_2, u_2) are compared; q_1, u_1 are fixed by
  // g_1 = gamma_1 = 0 (a perturbation off the manifold is not an admissible initial state).
  core::SystemDescription d = plasticDoubleMass();
  d.master->q0 = Eigen::Vector2d(1.6, 1.9);  // g_1 = q_1 + g_r1 = 0
  d.master->u0 = Eigen::Vector2d(0.0, 0.4);
  const core::LinearLagrangianSystem sys(d);
  const core::TangentOptions opt = testOptions();
  const Eigen::VectorXd x0 = initialState(d);
  const double t1 =
      5.0;  // an impact of mass 2 while mass 1 is stuck (t ~ 3.59), the opening (t ~ 4.57)
  const core::FundamentalMatrixResult r = core::fundamentalMatrix(sys, x0, 0.0, t1, opt);
  for (const auto& e : r.events)
    BOOST_TEST_MESSAGE("stuck phase: t = " << e.t << " " << toString(e.kind) << " "
                                           << core::tangentFlagNames(e.flags));
  int openings = 0;
  for (const auto& e : r.events)
    if (e.kind == core::TangentEventKind::Opening) ++openings;
  BOOST_TEST(openings >= 1);
  const Eigen::MatrixXd fd = finiteDifferenceJacobian(sys, x0, t1, opt, kFdStep);
  for (int j : {1, 3}) {
    BOOST_TEST_INFO("column " << j);
    BOOST_TEST(relativeError(r.Phi.col(j), fd.col(j)) <= kFdTolerance);
  }
}

BOOST_AUTO_TEST_CASE(grazing_is_flagged_or_thrown) {
  // An impact oscillator whose stop sits exactly at the free flight's turning point: the
  // first touch has gamma- ~ 0. Flag: reported in the event; Throw: laws::NumericalError.
  core::ImpactOscillatorParameters p;
  p.g_r = 0.05;
  core::SystemDescription d = core::impactOscillatorExample(p);
  d.forcing = core::HarmonicSignal(1);  // no forcing, no damping: q = a sin t, top at t = pi/2
  d.master->q0(0) = 0.0;
  d.master->u0(0) = 0.05 * (1.0 + 1e-8);  // a = g_r (1 + 1e-8): gamma- ~ 7e-6 << 1e-3 |u0|
  d.allow_undamped = true;
  d.C(0, 0) = 0.0;
  const core::LinearLagrangianSystem sys(d);
  core::TangentOptions opt = testOptions();
  const core::FundamentalMatrixResult r =
      core::fundamentalMatrix(sys, initialState(d), 0.0, 3.0, opt);
  BOOST_TEST(!r.differentiable());
  BOOST_TEST((r.flags & core::kTangentGrazing) != 0u);
  opt.on_nondifferentiable = core::NonDifferentiableAction::Throw;
  BOOST_CHECK_THROW((void)core::fundamentalMatrix(sys, initialState(d), 0.0, 3.0, opt),
                    laws::NumericalError);
}
