#define BOOST_TEST_MODULE core.tangent
#include <boost/test/unit_test.hpp>

#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <cmath>
#include <complex>
#include <string>

#include "fixtures.hpp"
#include "impactkit/core/examples/examples.hpp"
#include "impactkit/core/tangent/tangent_propagator.hpp"
#include "impactkit/laws/errors.hpp"
#include "tangent_support.hpp"

using namespace impactkit;
using namespace impactkit::test;  // tangent_support.hpp, fixtures.hpp

namespace {

core::SystemDescription withLaw(core::SystemDescription d, laws::ImpactLawKind kind) {
  d.impact_law.kind = kind;
  return d;
}

// A 3-DOF chain with three coupled contacts (every pair of W's columns overlaps, G full).
core::SystemDescription chainThreeContacts() {
  core::SystemDescription s = impactkit::test::coupledThreeDof();
  s.name = "three-dof-three-contacts";
  s.W.resize(3, 3);
  s.W << 1.0, 0.3, 0.0,  //
      0.4, 1.0, 0.3,     //
      0.0, 0.5, 1.0;
  s.g_r = Eigen::Vector3d(0.25, 0.15, 0.35);
  s.forcing = core::HarmonicSignal(3, {core::Harmonic{Eigen::Vector3d(0.8, -1.0, 1.2), 1.1, 0.0}});
  s.gap_offset = core::HarmonicSignal(3);
  s.impact_law = {laws::ImpactLawKind::Poisson, Eigen::Vector3d(0.7, 0.6, 0.8)};
  s.master = core::InitialState{Eigen::Vector3d(0.1, 0.0, -0.2), Eigen::Vector3d(-0.5, 0.2, 0.3)};
  return s;
}

struct Counts {
  int impacts = 0, captures = 0, openings = 0;
  std::vector<int> contacts;
};

Counts count(const core::FundamentalMatrixResult& r) {
  Counts c;
  for (const auto& e : r.events) {
    if (e.kind == core::TangentEventKind::Impact) ++c.impacts;
    if (e.kind == core::TangentEventKind::Capture) ++c.captures;
    if (e.kind == core::TangentEventKind::Opening) ++c.openings;
    for (int i : e.contacts)
      if (std::find(c.contacts.begin(), c.contacts.end(), i) == c.contacts.end())
        c.contacts.push_back(i);
  }
  return c;
}

// Phi from the tangent against central differences of the plain master run.
void checkAgainstFiniteDifferences(const core::SystemDescription& d, double t1, int min_impacts,
                                   int contacts_hit) {
  BOOST_TEST_CONTEXT(d.name << " (" << laws::toString(d.impact_law.kind) << "), t1 = " << t1) {
    const core::LinearLagrangianSystem sys(d);
    const core::TangentOptions opt = testOptions();
    const Eigen::VectorXd x0 = initialState(d);
    const core::FundamentalMatrixResult r = core::fundamentalMatrix(sys, x0, 0.0, t1, opt);
    const Counts c = count(r);
    BOOST_TEST(r.differentiable());  // away from grazing, simultaneity, degeneracy
    BOOST_TEST(c.impacts >= min_impacts);
    BOOST_TEST(c.captures == 0);
    BOOST_TEST(static_cast<int>(c.contacts.size()) == contacts_hit);
    // The same trajectory as the plain run.
    BOOST_TEST(relativeError(r.x1, flowMap(sys, x0, t1, opt)) <= 1e-14);
    const Eigen::MatrixXd fd = finiteDifferenceJacobian(sys, x0, t1, opt, kFdStep);
    const double err = relativeError(r.Phi, fd);
    BOOST_TEST_MESSAGE(d.name << " " << laws::toString(d.impact_law.kind) << ": " << c.impacts
                              << " impacts, |Phi|max = " << r.Phi.cwiseAbs().maxCoeff()
                              << ", relative error vs FD " << err);
    BOOST_TEST(err <= kFdTolerance);
  }
}

}  // namespace

BOOST_AUTO_TEST_CASE(one_contact_newton_and_poisson_match_finite_differences) {
  for (auto kind : {laws::ImpactLawKind::Newton, laws::ImpactLawKind::Poisson})
    checkAgainstFiniteDifferences(withLaw(core::impactOscillatorExample(), kind), 12.0, 4, 1);
}

BOOST_AUTO_TEST_CASE(two_contacts_newton_and_poisson_match_finite_differences) {
  for (auto kind : {laws::ImpactLawKind::Newton, laws::ImpactLawKind::Poisson}) {
    checkAgainstFiniteDifferences(withLaw(core::doubleMassExample(), kind), 12.0, 4, 2);
  }
}

BOOST_AUTO_TEST_CASE(three_coupled_contacts_newton_and_poisson_match_finite_differences) {
  for (auto kind : {laws::ImpactLawKind::Newton, laws::ImpactLawKind::Poisson})
    checkAgainstFiniteDifferences(withLaw(chainThreeContacts(), kind), 15.0, 3, 3);
}

BOOST_AUTO_TEST_CASE(without_contacts_phi_is_the_free_flight_exponential) {
  // The chain with its stops out of reach: Phi = e^{A t} with A = [0 I; -M^-1 K  -M^-1 C],
  // built here from M, C, K and exponentiated through A's eigendecomposition (V e^{Lambda t}
  // V^-1), independent of ModeFlow's generator and of the Pade exponential.
  core::SystemDescription d = chainThreeContacts();
  d.g_r = Eigen::Vector3d::Constant(1e3);
  const core::LinearLagrangianSystem sys(d);
  const double t1 = 7.3;
  const core::FundamentalMatrixResult r =
      core::fundamentalMatrix(sys, initialState(d), 0.0, t1, testOptions());
  BOOST_TEST(r.events.size() == 0u);
  const Eigen::MatrixXd Minv = d.M.inverse();
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(6, 6);
  A.topRightCorner(3, 3).setIdentity();
  A.bottomLeftCorner(3, 3) = -Minv * d.K;
  A.bottomRightCorner(3, 3) = -Minv * d.C;
  const Eigen::EigenSolver<Eigen::MatrixXd> es(A);
  const Eigen::MatrixXcd V = es.eigenvectors();
  const Eigen::VectorXcd expLambda = (es.eigenvalues() * t1).array().exp();
  const Eigen::MatrixXd expected = (V * expLambda.asDiagonal() * V.inverse()).real();
  BOOST_TEST(relativeError(r.Phi, expected) <= 1e-10);
  BOOST_TEST(std::abs(r.trace_integral - A.trace() * t1) <= 1e-12);
  // The propagator in pieces gives the same product.
  core::TangentPropagator p(sys, initialState(d), 0.0, testOptions());
  Eigen::MatrixXd Q = Eigen::MatrixXd::Identity(6, 6);
  for (double t : {1.0, 2.5, 2.5, 7.3}) p.advanceTo(t, Q);
  BOOST_TEST(relativeError(Q, expected) <= 1e-10);
  BOOST_TEST(p.time() == t1);
}

BOOST_AUTO_TEST_CASE(liouville_det_phi_is_exp_trace_integral_times_saltation_dets) {
  // Without captures: det Phi = exp(int tr A dt) prod det S_k. Independently of the tangent's
  // bookkeeping: tr A = -tr(M^-1 C) in free flight, and for an impact of one contact on its
  // own (Newton or Poisson, free flight before and after) det S = e_i^2 (docs/tangent.md:
  // det R_x = -e_i, h_x R_x^-1 (F+ - R_x F-) / gamma- = gamma+/gamma- - 1 = -e_i - 1).
  for (const auto& d0 :
       {core::impactOscillatorExample(), core::doubleMassExample(), chainThreeContacts()}) {
    for (auto kind : {laws::ImpactLawKind::Newton, laws::ImpactLawKind::Poisson}) {
      const core::SystemDescription d = withLaw(d0, kind);
      BOOST_TEST_CONTEXT(d.name << " " << laws::toString(kind)) {
        const core::LinearLagrangianSystem sys(d);
        const double t1 = 15.0;
        const core::FundamentalMatrixResult r =
            core::fundamentalMatrix(sys, initialState(d), 0.0, t1, testOptions());
        BOOST_TEST(r.differentiable());
        double log_det_expected = -(d.M.inverse() * d.C).trace() * t1;
        double sum_from_log = 0.0, trace_from_log = 0.0;
        for (const auto& e : r.events) {
          if (e.kind == core::TangentEventKind::Other && e.t == 0.0) {
            // The start instant of the double mass (g_1(0) = 0, gamma_1(0) > 0: it leaves).
            BOOST_TEST(e.det_S == 1.0);
            continue;
          }
          BOOST_TEST_INFO("event at t = " << e.t << ", flags " << core::tangentFlagNames(e.flags));
          BOOST_TEST(toString(e.kind) == "impact");
          BOOST_REQUIRE(e.contacts.size() == 1u);
          const double ei = d.impact_law.restitution(e.contacts.front());
          log_det_expected += 2.0 * std::log(ei);
          BOOST_TEST(std::abs(e.det_S - ei * ei) <= 1e-12);
          sum_from_log += e.log_abs_det_S;
          trace_from_log += e.trace_integral_before;
        }
        const double log_det = std::log(std::abs(r.Phi.partialPivLu().determinant()));
        BOOST_TEST(std::abs(log_det - log_det_expected) <= 1e-9);
        BOOST_TEST(std::abs(log_det - (r.trace_integral + r.sum_log_abs_det_S)) <= 1e-9);
        BOOST_TEST(std::abs(sum_from_log - r.sum_log_abs_det_S) <= 1e-12);
        // The phases' trace integrals from the event log plus the tail after the last event.
        const double t_last = r.events.empty() ? 0.0 : r.events.back().t;
        const double tail = -(d.M.inverse() * d.C).trace() * (t1 - t_last);
        BOOST_TEST(std::abs(trace_from_log + tail - r.trace_integral) <= 1e-12);
      }
    }
  }
}

BOOST_AUTO_TEST_CASE(propagator_in_pieces_equals_one_fundamental_matrix) {
  // The stateful propagator (what a Lyapunov run uses) stepped through the impacts in pieces of
  // 0.7 s gives the same product, the same events, and per-step logs that add up.
  const core::SystemDescription d = core::doubleMassExample();
  const core::LinearLagrangianSystem sys(d);
  const double t1 = 12.0;
  const core::FundamentalMatrixResult whole =
      core::fundamentalMatrix(sys, initialState(d), 0.0, t1, testOptions());
  core::TangentPropagator p(sys, initialState(d), 0.0, testOptions());
  Eigen::MatrixXd Q = Eigen::MatrixXd::Identity(4, 4);
  std::size_t events = 0;
  double trace = 0.0, logdet = 0.0;
  for (double t = 0.7;; t = std::min(t + 0.7, t1)) {
    p.advanceTo(t, Q);
    BOOST_TEST(p.lastStep().t_to == t);
    events += p.lastStep().events.size();
    trace += p.lastStep().trace_integral;
    logdet += p.lastStep().sum_log_abs_det_S;
    BOOST_TEST(!p.lastStep().captured);
    if (t == t1) break;
  }
  BOOST_TEST(relativeError(Q, whole.Phi) <= 1e-12);
  BOOST_TEST(relativeError(p.state(), whole.x1) <= 1e-13);
  BOOST_TEST(events == whole.events.size());
  BOOST_TEST(std::abs(trace - whole.trace_integral) <= 1e-12);
  BOOST_TEST(std::abs(logdet - whole.sum_log_abs_det_S) <= 1e-12);
  // Two columns carried instead of the identity: Phi Q0.
  core::TangentPropagator p2(sys, initialState(d), 0.0, testOptions());
  Eigen::MatrixXd Q2(4, 2);
  Q2 << 1, 0, 0, 1, 0.5, 0, 0, -0.5;
  const Eigen::MatrixXd expected = whole.Phi * Q2;
  p2.advanceTo(t1, Q2);
  BOOST_TEST(relativeError(Q2, expected) <= 1e-12);
}

BOOST_AUTO_TEST_CASE(bad_input_is_reported_with_its_field) {
  const core::LinearLagrangianSystem sys(core::doubleMassExample());
  auto field = [](auto f) {
    try {
      f();
    } catch (const laws::InputError& e) {
      return e.field();
    }
    return std::string("(nothing thrown)");
  };
  const Eigen::VectorXd x0 = initialState(core::doubleMassExample());
  BOOST_TEST(field([&] { (void)core::fundamentalMatrix(sys, Eigen::VectorXd::Zero(3), 0, 1); }) ==
             "x0");
  BOOST_TEST(field([&] { (void)core::fundamentalMatrix(sys, x0, 1.0, 1.0); }) == "t1");
  core::TangentOptions o;
  o.grazing_tolerance = -1.0;
  BOOST_TEST(field([&] { (void)core::fundamentalMatrix(sys, x0, 0, 1, o); }) ==
             "tangent.grazing_tolerance");
  o = {};
  o.simulation.integrator.kind = core::IntegratorKind::TimeStep;
  BOOST_TEST(field([&] { (void)core::fundamentalMatrix(sys, x0, 0, 1, o); }) ==
             "tangent.simulation.integrator.kind");
  o = {};
  o.simulation.integrator.rtol = -1.0;
  BOOST_TEST(field([&] { (void)core::fundamentalMatrix(sys, x0, 0, 1, o); }) ==
             "tangent.simulation.integrator.rtol");
  core::TangentPropagator p(sys, x0, 0.0);
  Eigen::MatrixXd Q = Eigen::MatrixXd::Identity(3, 3);
  BOOST_TEST(field([&] { p.advanceTo(1.0, Q); }) == "Q");
}
