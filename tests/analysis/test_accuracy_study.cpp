#define BOOST_TEST_MODULE analysis.accuracy_study
#include <boost/test/unit_test.hpp>

#include <cmath>
#include <string>
#include <vector>

#include "impactkit/analysis/accuracy_study.hpp"
#include "impactkit/core/examples/examples.hpp"
#include "impactkit/core/model/linear_lagrangian_system.hpp"

// The study compares every configuration with the exact piecewise-LTI flow, an integrator that
// shares no code with CVODE's smooth phases (matrix exponentials and closed-form root brackets
// vs a variable-order multistep method with CVODE's root finder).

namespace {

using namespace impactkit;

// A forced, damped 1-DOF impact oscillator against one stop: x'' + 0.2 x' + x = 0.6 cos(0.8 t),
// g = x + 0.25 >= 0, Newton e = 0.6, from rest at x = 0. The damping and the dissipative stop
// make it settle on a periodic impacting orbit (not chaotic): integration errors do not grow
// exponentially from impact to impact, so event-time errors measure the integrator.
core::LinearLagrangianSystem forcedOscillator() {
  core::SystemDescription s;
  s.name = "forced-1dof";
  s.M = Eigen::MatrixXd::Identity(1, 1);
  s.C = Eigen::MatrixXd::Constant(1, 1, 0.2);
  s.K = Eigen::MatrixXd::Identity(1, 1);
  s.W = Eigen::MatrixXd::Identity(1, 1);
  s.g_r = Eigen::VectorXd::Constant(1, 0.25);
  s.forcing = core::HarmonicSignal(1, {{Eigen::VectorXd::Constant(1, 0.6), 0.8, 0.0}});
  s.gap_offset = core::HarmonicSignal(1);
  s.impact_law = {laws::ImpactLawKind::Newton, Eigen::VectorXd::Constant(1, 0.6)};
  s.master = core::InitialState{Eigen::VectorXd::Zero(1), Eigen::VectorXd::Zero(1)};
  return core::LinearLagrangianSystem(s);
}

}  // namespace

BOOST_AUTO_TEST_CASE(cvode_event_time_errors_decrease_with_rtol_on_a_periodic_oscillator) {
  const auto sys = forcedOscillator();
  analysis::AccuracyRequest rq;
  rq.master = *sys.description().master;
  rq.t_end = 200.0;
  rq.events = 40;
  rq.times = {10.0, 50.0, 100.0, 200.0};
  const std::vector<double> rtols{1e-4, 1e-6, 1e-8, 1e-10, 1e-12};
  rq.configurations = analysis::accuracySweep(rtols, {}, core::SimulationOptions{});
  // A configuration that cannot run is recorded, the study goes on.
  analysis::AccuracyConfiguration broken{"broken", "cvode", {}};
  broken.options.integrator.rtol = -1.0;
  rq.configurations.push_back(broken);
  const auto r = analysis::runAccuracyStudy(sys, rq);
  BOOST_TEST_REQUIRE(r.reference.master_events >= 40u);
  std::vector<double> err;
  BOOST_TEST_REQUIRE(r.rows.size() == rtols.size() + 1);
  for (std::size_t i = 0; i < rtols.size(); ++i) {
    const double rtol = rtols[i];
    const auto& row = r.rows[i];  // rows come in the order of the configurations
    BOOST_TEST(row.options.integrator.rtol == rtol);
    BOOST_TEST_REQUIRE(row.status == "ok");
    BOOST_TEST(row.events_compared == 40);
    BOOST_TEST(row.events_missing == 0);
    BOOST_TEST(row.events_extra == 0);
    BOOST_TEST_MESSAGE("rtol " << rtol << ": event-time error " << row.event_time_error
                               << ", state error " << row.state_error << ", CVODE steps "
                               << row.cvode.steps);
    err.push_back(row.event_time_error);
  }
  // Monotone within a factor of 3 from one tolerance to the next (CVODE's global error is not
  // exactly proportional to rtol), and a clear overall decrease over 8 decades.
  for (std::size_t i = 1; i < err.size(); ++i) BOOST_TEST(err[i] <= 3.0 * err[i - 1]);
  BOOST_TEST(err.back() < 1e-4 * err.front());
  // At rtol 1e-12 CVODE reproduces the exact event times to ~1e-9.
  BOOST_TEST(err.back() < 1e-9);
  const auto& b = r.rows.back();
  BOOST_TEST(b.status.rfind("error: integrator.rtol", 0) == 0, b.status);
  BOOST_TEST(std::isnan(b.event_time_error));
}

BOOST_AUTO_TEST_CASE(double_mass_first_25_impacts_exact_vs_cvode_1e12) {
  // The first 25 master impacts (all before the first accumulation near t = 18 s) of the exact
  // flow against CVODE at rtol 1e-12 (atol 1e-14) and 1e-13 (atol 1e-15). The master is
  // chaotic: CVODE's own error at the first impact (~100 rtol) is amplified by about 1e4 by
  // impact 25 (the slow impacts 18-25, |gamma-| ~ 1e-2, turn a gap error into a 100x larger
  // time error). So the agreement on all 25 is bounded by what CVODE's tolerance allows, not by
  // the exact flow: the evidence that the difference is CVODE's is that it shrinks in
  // proportion to rtol (10x tighter rtol, about 10x smaller difference).
  const core::LinearLagrangianSystem sys(core::doubleMassExample());
  const auto& d = sys.description();
  analysis::AccuracyRequest rq;
  rq.master = *d.master;
  rq.slave = *d.slave;
  rq.t_end = 18.0;
  rq.events = 25;
  rq.times = {1.0, 5.0, 10.0};
  rq.configurations = analysis::accuracySweep({1e-12, 1e-13}, {}, core::SimulationOptions{});
  const auto r = analysis::runAccuracyStudy(sys, rq);
  BOOST_TEST_REQUIRE(r.reference.master_events >= 25u);
  const auto& row = r.rows[0];
  const auto& tight = r.rows[1];
  BOOST_TEST_REQUIRE(row.status == "ok");
  BOOST_TEST_REQUIRE(tight.status == "ok");
  for (const auto* x : {&row, &tight}) {
    BOOST_TEST(x->events_compared == 25);
    BOOST_TEST(x->events_missing == 0);
    BOOST_TEST(x->events_extra == 0);
  }
  BOOST_TEST_MESSAGE("double mass, exact vs CVODE rtol 1e-12: first impact "
                     << std::abs(row.event_errors[0]) << ", all 25 " << row.event_time_error
                     << "; rtol 1e-13: all 25 " << tight.event_time_error
                     << "; rtol 1e-12 state error at 1,5,10 s " << row.state_error << ", V error "
                     << row.V_error << ", agreement at 10 s " << row.agreement);
  BOOST_TEST(std::abs(row.event_errors[0]) < 1e-9);                 // measured 8.6e-11
  BOOST_TEST(row.event_time_error < 1e-6);                          // measured 5.0e-7 (see above)
  BOOST_TEST(tight.event_time_error < 0.3 * row.event_time_error);  // measured ratio 0.093
  // The horizon configuration is the tightest CVODE run; it agrees to 1e-6 at t = 10 s.
  BOOST_TEST(r.horizon_label == tight.label);
  BOOST_TEST(r.horizon_agrees_at_agreement_time);
  BOOST_TEST(row.agreement < 1e-6);
  BOOST_TEST(row.V_error < 1e-8);  // measured 1.7e-9 of V0
}
