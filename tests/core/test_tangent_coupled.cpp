// The tangent through impacts on several contacts at once (docs/tangent.md): a closed set of two
// contacts that G couples, where the Newton and Poisson laws give different post-impact states
// and saltation matrices, and simultaneous impacts, coupled (flagged: the order matters) and
// uncoupled (composed, not flagged), each against central finite differences of the plain run.

#define BOOST_TEST_MODULE core.tangent_coupled
#include <boost/test/unit_test.hpp>

#include <Eigen/LU>
#include <Eigen/QR>
#include <cmath>
#include <string>
#include <vector>

#include "fixtures.hpp"
#include "impactkit/core/tangent/tangent_propagator.hpp"
#include "impactkit/laws/errors.hpp"
#include "tangent_support.hpp"

using namespace impactkit;
using namespace impactkit::test;  // tangent_support.hpp, fixtures.hpp

namespace {

// The coupled 3-DOF chain of fixtures.hpp with contact 0's direction turned so that
// G_01 = -0.4 / ... < 0 (W_10 = -0.6), a constant force -1.5 on mass 0 that presses contact 0
// onto its stop, and Poisson / Newton coefficients e = (0.9, 0.5). The master starts at rest on
// stop 0 (g_0 = gamma_0 = 0, in persistent contact) and contact 1 impacts while contact 0 is
// stuck: the law acts on J = {0, 1}. With G_01 < 0 both contacts take impulse; Newton keeps
// gamma_0+ = -e_0 gamma_0- = 0 (contact 0 stays stuck), Poisson's expansion (e_0 > e_1) sends
// contact 0 off its stop with gamma_0+ > 0: the two laws part at the first such impact.
core::SystemDescription pressedCoupledChain(laws::ImpactLawKind kind) {
  core::SystemDescription s = impactkit::test::coupledThreeDof();
  s.name = "three-dof-pressed-on-stop-0";
  s.W(1, 0) = -0.6;
  s.forcing = core::HarmonicSignal(3, {core::Harmonic{Eigen::Vector3d(0.0, 0.0, 1.2), 1.1, 0.0},
                                       core::Harmonic{Eigen::Vector3d(-1.5, 0.0, 0.0), 0.0, 0.0}});
  s.impact_law = {kind, Eigen::Vector2d(0.9, 0.5)};
  // g_0 = q_0 - 0.6 q_1 + 0.3 = 0 and gamma_0 = u_0 - 0.6 u_1 = 0.
  s.master = core::InitialState{Eigen::Vector3d(-0.24, 0.1, 0.0), Eigen::Vector3d(0.18, 0.3, 0.0)};
  return s;
}

// An orthonormal basis (columns) of the tangent space of {g_0 = 0, gamma_0 = 0}: the admissible
// initial perturbations of a start in persistent contact on stop 0.
Eigen::MatrixXd manifoldBasis(const core::SystemDescription& d, int contact) {
  const int f = d.dofs();
  Eigen::MatrixXd Cn = Eigen::MatrixXd::Zero(2, 2 * f);
  Cn.block(0, 0, 1, f) = d.W.col(contact).transpose();
  Cn.block(1, f, 1, f) = d.W.col(contact).transpose();
  const Eigen::MatrixXd K = Eigen::FullPivLU<Eigen::MatrixXd>(Cn).kernel();
  return Eigen::HouseholderQR<Eigen::MatrixXd>(K).householderQ() *
         Eigen::MatrixXd::Identity(2 * f, K.cols());
}

// Central differences of the plain run along the columns of B.
Eigen::MatrixXd directionalDifferences(const core::LinearLagrangianSystem& sys,
                                       const Eigen::VectorXd& x0, const Eigen::MatrixXd& B,
                                       double t1, const core::TangentOptions& o) {
  Eigen::MatrixXd fd(x0.size(), B.cols());
  for (Eigen::Index j = 0; j < B.cols(); ++j)
    fd.col(j) = (flowMap(sys, x0 + kFdStep * B.col(j), t1, o) -
                 flowMap(sys, x0 - kFdStep * B.col(j), t1, o)) /
                (2.0 * kFdStep);
  return fd;
}

// The first impact whose closed set holds two or more contacts.
const core::TangentEvent* firstMultiContactImpact(const core::FundamentalMatrixResult& r) {
  for (const auto& e : r.events)
    if (e.kind != core::TangentEventKind::Other && e.kind != core::TangentEventKind::Opening &&
        e.closed.size() >= 2)
      return &e;
  return nullptr;
}

// Two equal masses joined by a spring, each above its own stop, driven alike and started alike
// with equal restitution: the motion stays symmetric and both stops are hit at the same
// instants. W = I: G = W^T M^-1 W is diagonal (uncoupled); W = [1 0.3; 0.3 1]: G_01 = 0.6
// (coupled). C = 0.08 I leaves the velocities uncoupled; C = 0.08 I + 0.05 K couples them.
core::SystemDescription symmetricPair(bool coupled_G, bool coupled_C, laws::ImpactLawKind kind) {
  core::SystemDescription s;
  s.name = std::string("symmetric-pair, G ") + (coupled_G ? "coupled" : "diagonal") + ", C " +
           (coupled_C ? "coupled" : "diagonal");
  s.M = Eigen::Matrix2d::Identity();
  s.K.resize(2, 2);
  s.K << 2, -1, -1, 2;
  s.C = 0.08 * Eigen::MatrixXd::Identity(2, 2);
  if (coupled_C) s.C += 0.05 * s.K;
  s.W.resize(2, 2);
  if (coupled_G) {
    s.W << 1.0, 0.3, 0.3, 1.0;
  } else {
    s.W.setIdentity();
  }
  s.g_r = Eigen::Vector2d(0.3, 0.3);
  s.forcing = core::HarmonicSignal(2, {core::Harmonic{Eigen::Vector2d(0.4, 0.4), 1.3, 0.0}});
  s.gap_offset = core::HarmonicSignal(2);
  s.impact_law = {kind, Eigen::Vector2d(0.7, 0.7)};
  s.master = core::InitialState{Eigen::Vector2d(0.0, 0.0), Eigen::Vector2d(-0.8, -0.8)};
  return s;
}

// The first event with two impacting contacts.
const core::TangentEvent* firstSimultaneous(const core::FundamentalMatrixResult& r) {
  for (const auto& e : r.events)
    if (e.contacts.size() == 2u) return &e;
  return nullptr;
}

// A flagged simultaneous impact is a real corner: one-sided differences in q_0 (the perturbation
// moves contact 0's impact earlier or later than contact 1's) disagree at O(1) just after it.
void checkFlaggedCorner(const core::SystemDescription& d) {
  BOOST_TEST_CONTEXT(d.name << " (" << laws::toString(d.impact_law.kind) << ")") {
    const core::LinearLagrangianSystem sys(d);
    core::TangentOptions opt = testOptions();
    const Eigen::VectorXd x0 = initialState(d);
    const core::FundamentalMatrixResult first = core::fundamentalMatrix(sys, x0, 0.0, 2.0, opt);
    const core::TangentEvent* hit = firstSimultaneous(first);
    BOOST_TEST_REQUIRE(hit != nullptr);
    BOOST_TEST((hit->flags & core::kTangentSimultaneous) != 0u);
    BOOST_TEST((first.flags & core::kTangentSimultaneous) != 0u);
    const double t1 = hit->t + 0.5;
    Eigen::VectorXd dx = Eigen::VectorXd::Zero(4);
    dx(0) = 1.0;
    const Eigen::VectorXd x = flowMap(sys, x0, t1, opt);
    const Eigen::VectorXd forward = (flowMap(sys, x0 + kFdStep * dx, t1, opt) - x) / kFdStep;
    const Eigen::VectorXd backward = (x - flowMap(sys, x0 - kFdStep * dx, t1, opt)) / kFdStep;
    const double corner = relativeError(forward, backward);
    BOOST_TEST_MESSAGE(d.name << " " << laws::toString(d.impact_law.kind)
                              << ": one-sided differences across the corner differ by " << corner);
    BOOST_TEST(corner > 1e-3);
    opt.on_nondifferentiable = core::NonDifferentiableAction::Throw;
    BOOST_CHECK_THROW((void)core::fundamentalMatrix(sys, x0, 0.0, t1, opt), laws::NumericalError);
  }
}

}  // namespace

BOOST_AUTO_TEST_CASE(newton_and_poisson_differ_on_a_coupled_closed_set_and_match_fd) {
  const double t1 = 5.6;
  std::vector<core::FundamentalMatrixResult> results;
  std::vector<Eigen::VectorXd> plain;
  for (auto kind : {laws::ImpactLawKind::Newton, laws::ImpactLawKind::Poisson}) {
    const core::SystemDescription d = pressedCoupledChain(kind);
    BOOST_TEST_CONTEXT(d.name << " (" << laws::toString(kind) << ")") {
      const core::LinearLagrangianSystem sys(d);
      BOOST_TEST_REQUIRE(sys.delassus()(0, 1) < -0.1);  // G couples the two contacts
      const core::TangentOptions opt = testOptions();
      const Eigen::VectorXd x0 = initialState(d);
      core::FundamentalMatrixResult r = core::fundamentalMatrix(sys, x0, 0.0, t1, opt);
      for (const auto& e : r.events)
        BOOST_TEST_MESSAGE(laws::toString(kind)
                           << ": t = " << e.t << " " << toString(e.kind)
                           << " |J| = " << e.closed.size() << " det S = " << e.det_S << " "
                           << core::tangentFlagNames(e.flags));
      BOOST_TEST(r.differentiable());
      BOOST_TEST_REQUIRE(!r.events.empty());
      BOOST_TEST(r.events.front().captured == std::vector<int>{0});  // starts stuck on stop 0
      const core::TangentEvent* multi = firstMultiContactImpact(r);
      BOOST_TEST_REQUIRE(multi != nullptr);  // an impact of contact 1 while 0 is stuck
      BOOST_TEST(multi->contacts == std::vector<int>{1});
      BOOST_TEST(multi->closed == (std::vector<int>{0, 1}));
      // Newton leaves contact 0 stuck (gamma_0+ = 0), Poisson's expansion releases it.
      if (kind == laws::ImpactLawKind::Newton) {
        BOOST_TEST(multi->opened.empty());
      } else {
        BOOST_TEST(multi->opened == std::vector<int>{0});
      }
      BOOST_TEST(relativeError(r.x1, flowMap(sys, x0, t1, opt)) <= 1e-14);
      // Phi on the admissible perturbations (the tangent space of g_0 = gamma_0 = 0) against
      // central differences of the plain run along an orthonormal basis of it.
      const Eigen::MatrixXd B = manifoldBasis(d, 0);
      const Eigen::MatrixXd fd = directionalDifferences(sys, x0, B, t1, opt);
      const double err = relativeError(r.Phi * B, fd);
      BOOST_TEST_MESSAGE(laws::toString(kind)
                         << ": |Phi B|max = " << (r.Phi * B).cwiseAbs().maxCoeff()
                         << ", relative error vs FD " << err);
      BOOST_TEST(err <= kFdTolerance);
      plain.push_back(flowMap(sys, x0, t1, opt));
      results.push_back(std::move(r));
    }
  }
  BOOST_TEST_REQUIRE(results.size() == 2u);
  // The test can fail: the two laws give different flow maps and different saltation matrices
  // at the first impact on J = {0, 1} (the same instant and state before it).
  const double parted = relativeError(plain[0], plain[1]);
  BOOST_TEST_MESSAGE("Newton vs Poisson: x(t1) differ by " << parted << " (relative)");
  BOOST_TEST(parted > 1e-2);
  const core::TangentEvent* n = firstMultiContactImpact(results[0]);
  const core::TangentEvent* p = firstMultiContactImpact(results[1]);
  BOOST_TEST(n->t == p->t);
  const double s_diff = relativeError(n->S, p->S);
  BOOST_TEST_MESSAGE("Newton vs Poisson: saltation matrices at t = " << n->t << " differ by "
                                                                     << s_diff);
  BOOST_TEST(s_diff > 1e-2);
}

BOOST_AUTO_TEST_CASE(uncoupled_simultaneous_impacts_are_composed_and_match_fd) {
  for (auto kind : {laws::ImpactLawKind::Newton, laws::ImpactLawKind::Poisson}) {
    const core::SystemDescription d = symmetricPair(false, false, kind);
    BOOST_TEST_CONTEXT(d.name << " (" << laws::toString(kind) << ")") {
      const core::LinearLagrangianSystem sys(d);
      BOOST_TEST_REQUIRE(sys.delassus()(0, 1) == 0.0);
      const core::TangentOptions opt = testOptions();
      const Eigen::VectorXd x0 = initialState(d);
      const double t1 = 10.0;
      const core::FundamentalMatrixResult r = core::fundamentalMatrix(sys, x0, 0.0, t1, opt);
      int simultaneous = 0;
      double log_det_expected = -(d.M.inverse() * d.C).trace() * t1;
      for (const auto& e : r.events) {
        BOOST_TEST_INFO("t = " << e.t << " " << toString(e.kind) << " "
                               << core::tangentFlagNames(e.flags));
        BOOST_TEST(e.differentiable());
        BOOST_TEST(toString(e.kind) == "impact");
        if (e.contacts.size() == 2u) ++simultaneous;
        for (int c : e.contacts)
          log_det_expected += 2.0 * std::log(d.impact_law.restitution(c));  // det = e_i^2 each
      }
      BOOST_TEST(simultaneous >= 2);
      BOOST_TEST(r.differentiable());
      // Liouville with the composed events: det S = e_0^2 e_1^2 at a simultaneous impact.
      const double log_det = std::log(std::abs(r.Phi.partialPivLu().determinant()));
      BOOST_TEST(std::abs(log_det - log_det_expected) <= 1e-9);
      // Every perturbation of q_0 or u_0 separates the two impacts by O(h), one way or the
      // other: central differences straddle both orders and agree with Phi only if there is
      // no corner.
      const Eigen::MatrixXd fd = finiteDifferenceJacobian(sys, x0, t1, opt, kFdStep);
      const double err = relativeError(r.Phi, fd);
      BOOST_TEST_MESSAGE(d.name << " " << laws::toString(kind) << ": " << simultaneous
                                << " simultaneous impacts, relative error vs FD " << err);
      BOOST_TEST(err <= kFdTolerance);
    }
  }
}

BOOST_AUTO_TEST_CASE(coupled_simultaneous_impacts_are_flagged_and_have_a_corner) {
  // G couples the two contacts: the impact map itself depends on the order.
  for (auto kind : {laws::ImpactLawKind::Newton, laws::ImpactLawKind::Poisson}) {
    const core::SystemDescription d = symmetricPair(true, false, kind);
    BOOST_TEST_REQUIRE(core::LinearLagrangianSystem(d).delassus()(0, 1) > 0.1);
    checkFlaggedCorner(d);
  }
}

BOOST_AUTO_TEST_CASE(uncoupled_impacts_with_velocity_coupling_are_flagged_and_have_a_corner) {
  // G diagonal, so the impact map does not depend on the order, but C couples the velocities:
  // between the two impacts of a perturbed run, the first impact's velocity jump acts on the
  // other mass through C, differently in the two orders. The saltation products of the two
  // orders differ, and so do the one-sided differences.
  for (auto kind : {laws::ImpactLawKind::Newton, laws::ImpactLawKind::Poisson}) {
    const core::SystemDescription d = symmetricPair(false, true, kind);
    BOOST_TEST_REQUIRE(core::LinearLagrangianSystem(d).delassus()(0, 1) == 0.0);
    checkFlaggedCorner(d);
  }
}
