#define BOOST_TEST_MODULE core.validation
#include <boost/test/unit_test.hpp>

#include <cmath>
#include <functional>
#include <limits>
#include <string>

#include "impactkit/core/examples/examples.hpp"
#include "impactkit/core/integrators/integrator_options.hpp"
#include "impactkit/core/model/linear_lagrangian_system.hpp"

using namespace impactkit::core;

namespace {

// Applies `mutate` to the double-mass example and expects a ValidationError whose field is
// `field` and whose message contains `fragment`.
void expectInvalid(const std::function<void(SystemDescription&)>& mutate, const std::string& field,
                   const std::string& fragment) {
  SystemDescription d = doubleMassExample();
  mutate(d);
  try {
    const LinearLagrangianSystem s(d);
    BOOST_ERROR("expected a ValidationError for field " + field);
  } catch (const ValidationError& e) {
    BOOST_TEST(e.field() == field);
    BOOST_TEST(std::string(e.what()).find(fragment) != std::string::npos, "message: " << e.what());
    BOOST_TEST(std::string(e.what()).rfind(field + ":", 0) == 0, "message starts with the field");
  }
}

}  // namespace

BOOST_AUTO_TEST_CASE(examples_are_valid) {
  BOOST_CHECK_NO_THROW(LinearLagrangianSystem{doubleMassExample()});
  BOOST_CHECK_NO_THROW(LinearLagrangianSystem{beamExample()});
}

BOOST_AUTO_TEST_CASE(delassus_matrix_of_double_mass) {
  // W = I, M = diag(2, 2): G = M^-1 = diag(1/2, 1/2), by hand.
  const LinearLagrangianSystem s(doubleMassExample());
  BOOST_TEST(s.delassus().isApprox(0.5 * Eigen::Matrix2d::Identity(), 1e-15));
  BOOST_TEST(s.massInverseW().isApprox(0.5 * Eigen::Matrix2d::Identity(), 1e-15));
  const Eigen::Vector2d q(1.6, 1.8);
  BOOST_TEST(std::abs(s.gap(q, 0.0)(0)) < 1e-15);
  BOOST_TEST(std::abs(s.gap(q, 0.0)(1) - 0.3) < 1e-15);
  // V of eq. 47 for an error (dq, du) by hand: 1/2 (2*1 + 2*0) + 1/2 dq^T K dq with K =
  // [[2,-1],[-1,1]].
  BOOST_TEST(std::abs(s.incrementalEnergy(Eigen::Vector2d(1, 0), Eigen::Vector2d(1, 0)) -
                      (1.0 + 1.0)) < 1e-15);
}

BOOST_AUTO_TEST_CASE(coupled_delassus_by_solve_matches_closed_form) {
  SystemDescription d = doubleMassExample();
  d.M << 2.0, 0.5, 0.5, 1.0;
  d.W << 1.0, 0.0, 1.0, 1.0;
  const LinearLagrangianSystem s(d);
  // The 2x2 inverse in closed form, [[a, b], [b, c]]^-1 = [[c, -b], [-b, a]] / (a c - b^2).
  Eigen::Matrix2d Minv;
  Minv << 1.0, -0.5, -0.5, 2.0;
  Minv /= 2.0 * 1.0 - 0.25;
  const Eigen::Matrix2d G = d.W.transpose() * Minv * d.W;
  BOOST_TEST(s.delassus().isApprox(G, 1e-14));
}

BOOST_AUTO_TEST_CASE(every_validation_error_names_its_field) {
  expectInvalid([](auto& d) { d.M.resize(0, 0); }, "M", "empty");
  expectInvalid([](auto& d) { d.C = Eigen::Matrix3d::Identity(); }, "C", "3x3");
  expectInvalid([](auto& d) { d.K = Eigen::MatrixXd::Identity(2, 3); }, "K", "2x3");
  expectInvalid([](auto& d) { d.W = Eigen::MatrixXd::Identity(3, 2); }, "W", "3 rows");
  expectInvalid([](auto& d) { d.W = Eigen::MatrixXd::Zero(2, 0); }, "W", "no columns");
  expectInvalid([](auto& d) { d.g_r = Eigen::Vector3d::Zero(); }, "g_r", "3 entries");
  expectInvalid([](auto& d) { d.M(0, 1) = NAN; }, "M", "not finite");
  expectInvalid([](auto& d) { d.K(1, 0) = INFINITY; }, "K", "not finite");
  expectInvalid([](auto& d) { d.W(0, 0) = NAN; }, "W", "not finite");
  expectInvalid([](auto& d) { d.M(0, 1) = 0.1; }, "M", "not symmetric");
  expectInvalid([](auto& d) { d.K(0, 1) = -0.5; }, "K", "not symmetric");
  expectInvalid([](auto& d) { d.M(1, 1) = -1.0; }, "M", "not positive definite");
  expectInvalid([](auto& d) { d.K << 1.0, 2.0, 2.0, 1.0; }, "K", "not positive definite");
  expectInvalid([](auto& d) { d.C.setZero(); }, "C", "allow_undamped");
  expectInvalid([](auto& d) { d.C << 0.02, 0.0, 0.0, -0.01; }, "C", "not positive definite");
  expectInvalid([](auto& d) { d.W << 1.0, 2.0, 1.0, 2.0; }, "W", "linearly dependent");
  expectInvalid([](auto& d) { d.impact_law.restitution(1) = 1.2; }, "impact_law", "outside [0, 1]");
  expectInvalid([](auto& d) { d.impact_law.restitution(0) = -0.1; }, "impact_law",
                "outside [0, 1]");
  expectInvalid([](auto& d) { d.impact_law.restitution = Eigen::VectorXd::Constant(3, 0.5); },
                "impact_law", "3 coefficients");
  expectInvalid([](auto& d) { d.forcing = HarmonicSignal(3); }, "forcing", "dimension 3");
  expectInvalid([](auto& d) { d.gap_offset = HarmonicSignal(1); }, "gap_offset", "dimension 1");
  expectInvalid([](auto& d) { d.master->q0 = Eigen::Vector2d(1.5, 1.8); }, "master.q0",
                "violates contact 0");
  expectInvalid([](auto& d) { d.master->u0 = Eigen::Vector3d::Zero(); }, "master.u0", "3 entries");
  expectInvalid([](auto& d) { d.slave->q0(0) = NAN; }, "slave.q0", "not finite");
}

BOOST_AUTO_TEST_CASE(size_and_scale_limits_are_refused_at_load) {
  // Above the limit of degrees of freedom (checked before any factorisation).
  expectInvalid([](auto& d) { d.M = Eigen::MatrixXd::Identity(501, 501); }, "M",
                "501 degrees of freedom, above the limit of 500");
  // A subnormal mass passes every definiteness test but the LCPs fail on it later.
  expectInvalid([](auto& d) { d.M *= 1e-320; }, "M", "too small");
  expectInvalid([](auto& d) { d.K(0, 0) = 1e200; }, "K", "too large");
  expectInvalid([](auto& d) { d.W(0, 0) = 1e-200; }, "W", "too small");
  // Condition numbers against independent closed forms: diagonal matrices, cond = max/min.
  expectInvalid([](auto& d) { d.M = Eigen::Vector2d(1.0, 1e-13).asDiagonal(); }, "M",
                "condition number 1e+13 exceeds 1e+12");
  expectInvalid([](auto& d) { d.K = Eigen::Vector2d(1e13, 1.0).asDiagonal(); }, "K",
                "condition number 1e+13 exceeds 1e+12");
  // W with full column rank (singular values 1.4 and 7e-8 > 1e-10 x 1.4) but G = W^T M^-1 W
  // with condition (1.4 / 7e-8)^2 ~ 4e14 for M = I.
  expectInvalid(
      [](auto& d) {
        d.M.setIdentity();
        d.W << 1.0, 1.0, 0.0, 1e-7;
        d.master.reset();
        d.slave.reset();
      },
      "W", "Delassus matrix G = W^T M^-1 W has condition number");
  // Just inside the bound: accepted.
  SystemDescription d = doubleMassExample();
  d.K = Eigen::Vector2d(1e11, 1.0).asDiagonal();
  d.master.reset();
  d.slave.reset();
  BOOST_CHECK_NO_THROW(validate(d));
}

BOOST_AUTO_TEST_CASE(allow_undamped_accepts_zero_damping_only_when_asked) {
  SystemDescription d = doubleMassExample();
  d.C.setZero();
  d.allow_undamped = true;
  BOOST_CHECK_NO_THROW(LinearLagrangianSystem{d});
  d.C << 0.0, 0.0, 0.0, -0.1;  // an energy source is never allowed
  BOOST_CHECK_THROW(LinearLagrangianSystem{d}, ValidationError);
}

BOOST_AUTO_TEST_CASE(symmetry_tolerance_absorbs_round_off_only) {
  SystemDescription d = doubleMassExample();
  d.K(0, 1) += 1e-14;  // relative 5e-15: round-off, accepted and symmetrised
  const LinearLagrangianSystem s(d);
  BOOST_TEST(s.K()(0, 1) == s.K()(1, 0));
  d.K(0, 1) += 1e-6;
  BOOST_CHECK_THROW(LinearLagrangianSystem{d}, ValidationError);
}

BOOST_AUTO_TEST_CASE(initial_states_whose_energy_or_V0_overflows_are_rejected) {
  // 1/2 q^T K q with q = (1e200, 0) is ~1e400: beyond DBL_MAX ~1.8e308.
  expectInvalid([](auto& d) { d.slave->q0 = Eigen::Vector2d(1e200, 0.0); }, "slave.q0",
                "the energy overflows");
  expectInvalid([](auto& d) { d.master->u0 = Eigen::Vector2d(0.0, -1e200); }, "master.u0",
                "the energy overflows");
  // Each energy finite, V0 not: u_m = (c, 0), u_s = (-c, 0) with 1/2 M_00 c^2 = 0.4 DBL_MAX,
  // so 1/2 M_00 (2 c)^2 = 1.6 DBL_MAX (hand-derived; M_01 = 0 in the example).
  expectInvalid(
      [](auto& d) {
        BOOST_TEST_REQUIRE(d.M(0, 1) == 0.0);
        const double c = std::sqrt(0.8 * std::numeric_limits<double>::max() / d.M(0, 0));
        d.master->u0 = Eigen::Vector2d(c, 0.0);
        d.slave->u0 = Eigen::Vector2d(-c, 0.0);
      },
      "slave.u0", "V0 overflows");
  // Far from the master but V0 ~ 1e280 is finite: accepted (the observer runs it, docs/errors.md).
  SystemDescription d = doubleMassExample();
  d.slave->q0 = Eigen::Vector2d(1e140, 0.0);
  BOOST_CHECK_NO_THROW((void)LinearLagrangianSystem(d));
}

namespace {
// Expects validateSimulationOptions to throw std::invalid_argument starting with "option:" and
// containing `fragment`.
void expectBadOption(const SimulationOptions& o, const std::string& option,
                     const std::string& fragment) {
  try {
    validateSimulationOptions(o);
    BOOST_ERROR("expected std::invalid_argument for " + option);
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    BOOST_TEST(what.rfind(option + ":", 0) == 0, "message names the option: " << what);
    BOOST_TEST(what.find(fragment) != std::string::npos, "message: " << what);
  }
}
}  // namespace

BOOST_AUTO_TEST_CASE(simulation_options_name_the_option) {
  BOOST_CHECK_NO_THROW(validateSimulationOptions(SimulationOptions{}));
  // rtol: at least the unit round-off (SUNDIALS' UNIT_ROUNDOFF = DBL_EPSILON), a bound the
  // library cannot relax: CVODE's error test fails on every step below it.
  const double eps = std::numeric_limits<double>::epsilon();
  SimulationOptions o;
  o.integrator.rtol = eps;
  BOOST_CHECK_NO_THROW(validateSimulationOptions(o));
  for (const double rtol : {0.5 * eps, 1e-20, 1e-300}) {
    o.integrator.rtol = rtol;
    expectBadOption(o, "integrator.rtol", "below the unit round-off");
  }
  o.integrator.rtol = 0.0;
  expectBadOption(o, "integrator.rtol", "must be finite and > 0");
  o.integrator.rtol = std::nan("");
  expectBadOption(o, "integrator.rtol", "must be finite and > 0");
  o = SimulationOptions{};
  o.integrator.atol = 0.0;
  expectBadOption(o, "integrator.atol", "must be finite and > 0");
  o.integrator.atol = 1e-300;  // no floor: atol is in the state's units
  BOOST_CHECK_NO_THROW(validateSimulationOptions(o));
  // Upper bounds: a tolerance beyond them no longer resolves the events.
  o = SimulationOptions{};
  o.integrator.rtol = 1e-2;
  BOOST_CHECK_NO_THROW(validateSimulationOptions(o));
  o.integrator.rtol = 10.0;
  expectBadOption(o, "integrator.rtol", "10 is above 0.01");
  o = SimulationOptions{};
  o.integrator.atol = 1e10;
  expectBadOption(o, "integrator.atol", "is above 0.01");
  o = SimulationOptions{};
  o.zeno_velocity_tolerance = 0.5;
  expectBadOption(o, "zeno_velocity_tolerance", "0.5 is above 0.01");
  o = SimulationOptions{};
  o.contact_velocity_tolerance = 0.1;
  expectBadOption(o, "contact_velocity_tolerance", "above 0.01");
  o = SimulationOptions{};
  o.force_tolerance = 1.0;
  expectBadOption(o, "force_tolerance", "above 0.01");
  // Moreau-Jean's theta in [1/2, 1]: both ends accepted, A-stability lost below 1/2.
  o = SimulationOptions{};
  for (const double theta : {0.5, 0.75, 1.0}) {
    o.integrator.time_stepping.theta = theta;
    BOOST_CHECK_NO_THROW(validateSimulationOptions(o));
  }
  for (const double theta : {0.0, 0.2, 0.5 - eps}) {
    o.integrator.time_stepping.theta = theta;
    expectBadOption(o, "integrator.time_stepping.theta", "not A-stable");
  }
  for (const double theta : {1.0 + 2 * eps, 1.5}) {
    o.integrator.time_stepping.theta = theta;
    expectBadOption(o, "integrator.time_stepping.theta", "above 1");
  }
  o.integrator.time_stepping.theta = std::nan("");
  expectBadOption(o, "integrator.time_stepping.theta", "must be finite");
  o = SimulationOptions{};
  o.integrator.time_stepping.step = -1e-3;
  expectBadOption(o, "integrator.time_stepping.step", "must be finite and > 0");
  o = SimulationOptions{};
  o.integrator.max_step = -1.0;
  expectBadOption(o, "integrator.max_step", ">= 0");
}
