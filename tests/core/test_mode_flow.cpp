#define BOOST_TEST_MODULE core.mode_flow
#include <boost/test/unit_test.hpp>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <complex>

#include "impactkit/core/examples/examples.hpp"
#include "impactkit/core/integrators/mode_flow.hpp"

using namespace impactkit::core;

namespace {

// One mass m on a spring k and damper c, forced by F cos(w t), with one contact g = q + g_r.
SystemDescription oscillator(double m, double c, double k, double F, double w) {
  SystemDescription s;
  s.name = "oscillator";
  s.M = Eigen::MatrixXd::Constant(1, 1, m);
  s.C = Eigen::MatrixXd::Constant(1, 1, c);
  s.K = Eigen::MatrixXd::Constant(1, 1, k);
  s.W = Eigen::MatrixXd::Constant(1, 1, 1.0);
  s.g_r = Eigen::VectorXd::Constant(1, 10.0);
  s.forcing = HarmonicSignal(1, {Harmonic{Eigen::VectorXd::Constant(1, F), w, 0.0}});
  s.gap_offset = HarmonicSignal(1);
  s.impact_law = {impactkit::laws::ImpactLawKind::Poisson, Eigen::VectorXd::Constant(1, 0.5)};
  s.allow_undamped = c == 0.0;
  return s;
}

}  // namespace

BOOST_AUTO_TEST_CASE(damped_forced_oscillator_matches_closed_form) {
  // q'' + 2 zeta wn q' + wn^2 q = (F/m) cos(w t): homogeneous part in closed form plus the
  // steady state X cos(w t - delta) with X = (F/m) / sqrt((wn^2 - w^2)^2 + (2 zeta wn w)^2).
  const double m = 2.0, c = 0.3, k = 5.0, F = 1.5, w = 1.3;
  const LinearLagrangianSystem sys(oscillator(m, c, k, F, w));
  const ModeFlow flow(sys, {});
  const double wn = std::sqrt(k / m), zeta = c / (2 * std::sqrt(k * m));
  const double wd = wn * std::sqrt(1 - zeta * zeta);
  const double X = (F / m) / std::hypot(wn * wn - w * w, 2 * zeta * wn * w);
  const double delta = std::atan2(2 * zeta * wn * w, wn * wn - w * w);
  const double q0 = 0.4, u0 = -0.7;
  // q = e^{-zeta wn t}(A cos wd t + B sin wd t) + X cos(w t - delta)
  const double A = q0 - X * std::cos(-delta);
  const double B = (u0 + zeta * wn * A - X * w * std::sin(delta)) / wd;
  for (double t : {0.1, 1.0, 3.7, 12.0}) {
    Eigen::VectorXd q = Eigen::VectorXd::Constant(1, q0), u = Eigen::VectorXd::Constant(1, u0);
    flow.propagate(0.0, t, q, u);
    const double e = std::exp(-zeta * wn * t);
    const double q_exact =
        e * (A * std::cos(wd * t) + B * std::sin(wd * t)) + X * std::cos(w * t - delta);
    const double u_exact = e * ((-zeta * wn * A + wd * B) * std::cos(wd * t) +
                                (-zeta * wn * B - wd * A) * std::sin(wd * t)) -
                           X * w * std::sin(w * t - delta);
    BOOST_TEST(std::abs(q(0) - q_exact) < 1e-12, "t = " << t);
    BOOST_TEST(std::abs(u(0) - u_exact) < 1e-12, "t = " << t);
  }
}

BOOST_AUTO_TEST_CASE(undamped_resonance_grows_linearly) {
  // q'' + q = cos t, q(0) = q'(0) = 0: q = t sin(t) / 2 (secular growth, no particular-solution
  // singularity in the augmented formulation).
  const LinearLagrangianSystem sys(oscillator(1.0, 0.0, 1.0, 1.0, 1.0));
  const ModeFlow flow(sys, {});
  for (double t : {0.5, 5.0, 20.0}) {
    Eigen::VectorXd q = Eigen::VectorXd::Zero(1), u = Eigen::VectorXd::Zero(1);
    flow.propagate(0.0, t, q, u);
    BOOST_TEST(std::abs(q(0) - 0.5 * t * std::sin(t)) < 1e-12 * std::max(1.0, t));
  }
}

BOOST_AUTO_TEST_CASE(matrix_exponential_against_eigendecomposition) {
  // A second method: e^{A t} = V e^{Lambda t} V^-1 for the (diagonalizable) free double-mass mode.
  const LinearLagrangianSystem sys(doubleMassExample());
  const ModeFlow flow(sys, {});
  const Eigen::MatrixXd& A = flow.generator();
  const Eigen::EigenSolver<Eigen::MatrixXd> eig(A);
  const Eigen::MatrixXcd V = eig.eigenvectors();
  for (double t : {0.01, 0.7, 4.0}) {
    const Eigen::VectorXcd expl = (eig.eigenvalues() * t).array().exp();
    const Eigen::MatrixXcd E =
        V * expl.asDiagonal() *
        V.partialPivLu().solve(Eigen::MatrixXcd::Identity(A.rows(), A.cols()));
    BOOST_TEST((E.real() - flow.transition(t)).cwiseAbs().maxCoeff() < 1e-11, "t = " << t);
    BOOST_TEST(E.imag().cwiseAbs().maxCoeff() < 1e-11);
  }
  // Semigroup property e^{A (s + t)} = e^{A s} e^{A t}.
  BOOST_TEST(flow.transition(1.1).isApprox(flow.transition(0.4) * flow.transition(0.7), 1e-12));
}

BOOST_AUTO_TEST_CASE(stuck_mode_keeps_the_constraint_and_balances_forces) {
  // Double mass with contact 0 stuck: gamma_0 stays zero, and lambda_0 from the force rows equals
  // the force balance of mass 1 computed by hand: m1 u1' = 0 => lambda = (k1 + k2) q1 - k2 q2 +
  // (c1 + c2) u1 - c2 u2 (no forcing on mass 1).
  const auto d = doubleMassExample();
  const LinearLagrangianSystem sys(d);
  const ModeFlow flow(sys, {0});
  Eigen::VectorXd q(2), u(2);
  q << 1.6, 1.9;
  u << 0.0, -0.3;
  for (double t : {0.0, 0.3, 2.0}) {
    Eigen::VectorXd qt = q, ut = u;
    flow.propagate(1.0, t, qt, ut);
    BOOST_TEST(std::abs(ut(0)) < 1e-13);
    BOOST_TEST(std::abs(qt(0) - 1.6) < 1e-13);
    const Eigen::VectorXd z = flow.augment(qt, ut, 1.0 + t);
    const double lambda = (flow.forceRows() * z)(0);
    const double by_hand = 2.0 * qt(0) - qt(1) + 0.04 * ut(0) - 0.02 * ut(1);
    BOOST_TEST(std::abs(lambda - by_hand) < 1e-12);
    BOOST_TEST(std::abs((flow.gapRows() * z)(0) - (qt(0) - 1.6)) < 1e-14);
  }
}

BOOST_AUTO_TEST_CASE(beam_rheonomic_offset_in_gap_and_stuck_mode) {
  const LinearLagrangianSystem beam(beamExample());
  const ModeFlow free(beam, {});
  const Eigen::VectorXd q = beam.description().master->q0, u = Eigen::VectorXd::Constant(3, 0.1);
  const double t = 0.37;
  const Eigen::VectorXd z = free.augment(q, u, t);
  BOOST_TEST(std::abs((free.gapRows() * z)(0) - beam.gap(q, t)(0)) < 1e-15);
  BOOST_TEST(std::abs((free.velocityRows() * z)(0) - beam.constraintVelocity(u, t)(0)) < 1e-15);
  // Stuck on the moving stop: g stays 0 along the exact flow while the stop moves.
  const ModeFlow stuck(beam, {0});
  Eigen::VectorXd q0 = Eigen::VectorXd::Zero(3), u0 = Eigen::VectorXd::Zero(3);
  q0(0) = 0.03 / beam.W()(0, 0);  // g(q0, 0) = W_1 q_1 - e0 = 0
  u0 = beam.W().col(0) * (-beam.gapOffset().derivative(0.0)(0) / beam.W().col(0).squaredNorm());
  for (double dt : {0.1, 0.5, 1.3}) {
    Eigen::VectorXd qt = q0, ut = u0;
    stuck.propagate(0.0, dt, qt, ut);
    BOOST_TEST(std::abs(beam.gap(qt, dt)(0)) < 1e-12, "dt = " << dt);
    BOOST_TEST(std::abs(beam.constraintVelocity(ut, dt)(0)) < 1e-12, "dt = " << dt);
  }
}
