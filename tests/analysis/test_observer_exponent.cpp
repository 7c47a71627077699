#define BOOST_TEST_MODULE analysis.observer_exponent
#include <boost/test/unit_test.hpp>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <numbers>

#include "impactkit/analysis/observer_exponent.hpp"
#include "impactkit/core/engine/ensemble_slaves.hpp"
#include "impactkit/core/engine/slave_simulation.hpp"
#include "impactkit/core/examples/examples.hpp"
#include "impactkit/laws/errors.hpp"

using namespace impactkit;

namespace {

/// A forced 2-DOF system whose stops are never reached (g_r = 10 against motions ~ 1): the error
/// of the observer is the free flow e' = A e, so its exponent is the largest real part of A's
/// eigenvalues (heavily damped: real, distinct).
core::SystemDescription contactFree() {
  core::SystemDescription d = core::doubleMassExample();
  d.name = "contact-free";
  d.M << 1.0, 0.0, 0.0, 2.0;
  d.K << 2.0, -0.5, -0.5, 3.0;
  d.C << 5.0, -1.0, -1.0, 14.0;
  d.g_r = Eigen::VectorXd::Constant(d.contacts(), 10.0);
  d.slave.reset();
  return d;
}

}  // namespace

BOOST_AUTO_TEST_CASE(contact_free_error_exponent_is_the_slowest_eigenvalue) {
  const core::SystemDescription d = contactFree();
  const core::LinearLagrangianSystem system(d);
  const Eigen::Index f = d.M.rows();
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(2 * f, 2 * f);
  A.topRightCorner(f, f).setIdentity();
  A.bottomLeftCorner(f, f) = -d.M.llt().solve(d.K);
  A.bottomRightCorner(f, f) = -d.M.llt().solve(d.C);
  Eigen::EigenSolver<Eigen::MatrixXd> es(A);
  double top = -1e300;
  for (Eigen::Index i = 0; i < A.rows(); ++i) {
    BOOST_REQUIRE_SMALL(es.eigenvalues()(i).imag(), 1e-12);
    top = std::max(top, es.eigenvalues()(i).real());
  }
  analysis::ObserverExponentOptions o;
  o.transient = 150.0;  // the error aligns with the slowest eigenvector (gap ~ 0.2/s)
  o.t_end = 250.0;
  o.interval = 2.0;
  // Without contacts the error dynamics is linear at any size: a larger error keeps the
  // difference x_m - x_s far above the exact flows' round-off (~1e-13 of the state).
  o.size = 1e-3;
  o.simulation.integrator.kind = core::IntegratorKind::Exact;
  const auto r = analysis::observerExponent(system, *d.master, o);
  BOOST_TEST_MESSAGE("contact-free: lambda_obs = " << r.exponent << ", top eigenvalue " << top
                                                   << ", uncertainty " << r.uncertainty);
  BOOST_CHECK_EQUAL(r.master_events, 0u);
  // Exact flows for master and slave: the error is a difference of two round-off-accurate
  // states of size ~1 at delta ~ 1e-6, so ~1e-10 relative per segment.
  BOOST_CHECK_SMALL(r.exponent - top, 1e-7);
  BOOST_CHECK_CLOSE(r.V_decay_rate, -2 * top, 1e-4);
}

// A time shift changes nothing but the clock: the shifted system's forcing at t is the
// original's at t + a.
BOOST_AUTO_TEST_CASE(shifted_in_time_moves_the_forcing_phase) {
  const core::SystemDescription d = core::beamExample();  // forcing and r(t) both harmonic
  const double a = 3.7;
  const core::SystemDescription s = analysis::shiftedInTime(d, a);
  for (double t : {0.0, 0.4, 2.5}) {
    BOOST_CHECK_SMALL((s.forcing.value(t) - d.forcing.value(t + a)).norm(), 1e-12);
    BOOST_CHECK_SMALL((s.gap_offset.value(t) - d.gap_offset.value(t + a)).norm(), 1e-12);
  }
}

// With impacts (Example 1): against the observer run of core::simulateObserver, which integrates
// the error state (e, v) as a state of its own: the slope of log |e|_E over a long run from a
// small initial error.
BOOST_AUTO_TEST_CASE(example1_error_exponent_against_the_observer_run) {
  const core::SystemDescription d = core::doubleMassExample();
  const core::LinearLagrangianSystem system(d);
  analysis::ObserverExponentOptions o;
  o.transient = 20.0;
  o.t_end = 220.0;
  o.interval = 1.0;
  const auto r = analysis::observerExponent(system, *d.master, o);
  BOOST_TEST_MESSAGE("example 1: lambda_obs = " << r.exponent << " +- " << r.uncertainty
                                                << ", segments " << r.segments << ", longest "
                                                << r.longest_segment << ", smallest growth "
                                                << r.smallest_growth);
  BOOST_CHECK(std::isfinite(r.exponent));
  BOOST_CHECK_LT(r.exponent, 0.0);  // Theorem 1: the error contracts
  // The observer run: slave = master - delta e0, delta = 1e-4 X (small, linear regime; the error
  // state is integrated on its own, so its size does not meet the tolerances).
  const int f = system.dofs();
  Eigen::VectorXd e0 = Eigen::VectorXd::Ones(2 * f);
  e0 *= 1e-4 * r.state_scale / std::sqrt(2 * system.incrementalEnergy(e0.head(f), e0.tail(f)));
  core::InitialState slave{d.master->q0 - e0.head(f), d.master->u0 - e0.tail(f)};
  core::SimulationOptions so;
  so.dt_output = 1.0;
  core::EnergyRateFit fit;
  core::RunHooks hooks;
  hooks.on_sample = [&](const core::Sample& s) {
    if (s.kind == core::SampleKind::Grid && s.t >= o.transient)
      fit.add(s.t, 0.5 * std::log(2 * system.incrementalEnergy(s.e, s.v)));
  };
  (void)core::simulateObserver(system, *d.master, slave, o.t_end, so, {}, hooks);
  BOOST_TEST_MESSAGE("observer run: slope of log |e|_E = " << fit.slope());
  // Two estimators of one rate (an end-to-end ratio over renormalised segments, a least-squares
  // slope over one unrenormalised run): within 3 standard errors of the windows (a 99.7 % band
  // for a normal window mean).
  BOOST_CHECK_SMALL(r.exponent - fit.slope(), 3 * r.uncertainty);
}
