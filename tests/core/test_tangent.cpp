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
using impactkit::test::finiteDifferenceJacobian;
using impactkit::test::flowMap;
using impactkit::test::relativeError;

namespace {

// The claim of the brief: ~1e-6 relative against central differences.
constexpr double kFdTolerance = 1e-6;
// Central-difference step (relative): truncation ~ h^2 |x'''| and round-off ~ 1e-16 / h both
// far below kFdTolerance for the horizons below.
constexpr double kFdStep = 1e-6;

// Test options: impacts must be at least 1e-3 of the velocity scale away from grazing (a
// perturbation of kFdStep cannot change the event sequence), so a clear flag also says that.
core::TangentOptions testOptions() {
  core::TangentOptions o;
  o.grazing_tolerance = 1e-3;
  o.simultaneity_tolerance = 1e-3;  // no two impacts of coupled contacts within 1 ms
  return o;
}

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

Eigen::VectorXd initialState(const core::SystemDescription& d) {
  Eigen::VectorXd x(2 * d.dofs());
  x << d.master->q0, d.master->u0;
  return x;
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
