#define BOOST_TEST_MODULE core.tangent_cvode
#include <boost/test/unit_test.hpp>

#include <cmath>

#include "fixtures.hpp"
#include "impactkit/core/examples/examples.hpp"
#include "impactkit/core/tangent/tangent_propagator.hpp"
#include "tangent_support.hpp"

using namespace impactkit;
using namespace impactkit::test;  // tangent_support.hpp, fixtures.hpp

namespace {

// CVODE at rtol = 1e-12, atol = 1e-14: the engine's trajectory and event times and the
// variational equations are each accurate to ~1e-12 relative per unit time; through the
// events' saltation matrices (amplification |Phi| up to ~25 here) the two tangents agree to
// well within kAgreement. A tolerance of the integrators', not of the tangent.
constexpr double kAgreement = 1e-7;

core::TangentOptions options(core::IntegratorKind kind) {
  core::TangentOptions o;
  o.simulation.integrator.kind = kind;
  o.simulation.integrator.rtol = 1e-12;
  o.simulation.integrator.atol = 1e-14;
  o.grazing_tolerance = 1e-3;
  return o;
}

void compare(const core::SystemDescription& d, double t1) {
  BOOST_TEST_CONTEXT(d.name) {
    const core::LinearLagrangianSystem sys(d);
    const auto exact = core::fundamentalMatrix(sys, initialState(d), 0.0, t1,
                                               options(core::IntegratorKind::Exact));
    const auto cvode = core::fundamentalMatrix(sys, initialState(d), 0.0, t1,
                                               options(core::IntegratorKind::Cvode));
    BOOST_TEST(exact.differentiable());
    BOOST_TEST(cvode.differentiable());
    BOOST_REQUIRE(exact.events.size() == cvode.events.size());
    for (std::size_t k = 0; k < exact.events.size(); ++k) {
      BOOST_TEST(std::abs(exact.events[k].t - cvode.events[k].t) <= 1e-9);
      BOOST_TEST((exact.events[k].kind == cvode.events[k].kind));
    }
    const double err = relativeError(cvode.Phi, exact.Phi);
    BOOST_TEST_MESSAGE(d.name << ": " << exact.events.size() << " events, CVODE vs exact Phi "
                              << err << ", x1 " << relativeError(cvode.x1, exact.x1));
    BOOST_TEST(err <= kAgreement);
  }
}

}  // namespace

BOOST_AUTO_TEST_CASE(cvode_and_exact_tangents_agree) {
  compare(core::impactOscillatorExample(), 12.0);
  compare(core::doubleMassExample(), 12.0);
  core::SystemDescription plastic = core::doubleMassExample();
  plastic.name = "double-mass-plastic-1";  // capture and opening (test_tangent_contact.cpp)
  plastic.impact_law = {laws::ImpactLawKind::Newton, Eigen::Vector2d(0.0, 0.8)};
  compare(plastic, 7.6);
  core::SystemDescription chain = impactkit::test::coupledThreeDof();  // two coupled contacts
  chain.name = "three-dof";
  compare(chain, 15.0);
}
