#define BOOST_TEST_MODULE proofs_checks.proposition2_bounds
#include <boost/test/unit_test.hpp>

#include <Eigen/Cholesky>
#include <cmath>

#include "impactkit/core/examples/examples.hpp"
#include "impactkit/proofs_checks/proposition2_bounds.hpp"

using namespace impactkit;

namespace {
core::SystemDescription oneDof(double m, double c, double k) {
  core::SystemDescription s;
  s.M = Eigen::MatrixXd::Constant(1, 1, m);
  s.C = Eigen::MatrixXd::Constant(1, 1, c);
  s.K = Eigen::MatrixXd::Constant(1, 1, k);
  s.W = Eigen::MatrixXd::Constant(1, 1, 1.0);
  s.g_r = Eigen::VectorXd::Constant(1, 0.5);
  s.forcing =
      core::HarmonicSignal(1, {core::Harmonic{Eigen::VectorXd::Constant(1, 2.0), 1.5, 0.0}});
  s.gap_offset = core::HarmonicSignal(1);
  s.impact_law = {laws::ImpactLawKind::Poisson, Eigen::VectorXd::Constant(1, 0.6)};
  s.master =
      core::InitialState{Eigen::VectorXd::Constant(1, 0.0), Eigen::VectorXd::Constant(1, 0.0)};
  s.allow_undamped = c == 0.0;
  return s;
}
}  // namespace

BOOST_AUTO_TEST_CASE(one_dof_constants_by_hand) {
  const double m = 2.0, c = 0.3, k = 8.0;
  const core::LinearLagrangianSystem s(oneDof(m, c, k));
  const auto p = proofs_checks::proposition2Constants(s, 0.5);
  BOOST_TEST(p.c1 == std::sqrt(k / m), boost::test_tools::tolerance(1e-14));
  BOOST_TEST(p.c2 == c / (m + c * c / k), boost::test_tools::tolerance(1e-14));
  BOOST_TEST(p.alpha == 0.5 * std::min(p.c1, p.c2), boost::test_tools::tolerance(1e-14));
  BOOST_TEST(p.P_positive_definite);
  BOOST_TEST(p.Q_positive_definite);
  // q_r: W^T (q - q_r) = g, i.e. W^T q_r = -g_r.
  BOOST_TEST(std::abs(p.q_r(0) + 0.5) < 1e-15);
  BOOST_TEST(p.f_max == 2.0);
  // For one DOF, P = [k, a m; a m, m] > 0 iff a^2 < k / m = c1^2 exactly: just above c1 it is not.
  const double a = 1.01 * p.c1;
  Eigen::Matrix2d P;
  P << k, a * m, a * m, m;
  BOOST_TEST((Eigen::LLT<Eigen::Matrix2d>(P).info() != Eigen::Success));
  // delta_1 solves lambda_min(Q) r^2 / 2 = max(b1, b2) r + b3.
  const double r = p.delta1, bm = std::max(p.b1, p.b2);
  BOOST_TEST(0.5 * p.lambda_min_Q * r * r == bm * r + p.b3, boost::test_tools::tolerance(1e-10));
}

BOOST_AUTO_TEST_CASE(double_mass_master_stays_in_the_invariant_set) {
  const core::LinearLagrangianSystem s(core::doubleMassExample());
  proofs_checks::Proposition2Options o;
  o.trajectories = 3;
  o.t_end = 30.0;
  const auto r = proofs_checks::checkProposition2(s, o);
  BOOST_TEST((r.status == proofs_checks::CheckStatus::Pass), r.message);
  BOOST_TEST(r.figures.at("entered") == 3.0);
  BOOST_TEST(r.figures.at("max_V_over_delta2_after_entry") <= 1.0);
}

BOOST_AUTO_TEST_CASE(undamped_system_fails) {
  // C = 0: c2 = 0, so no alpha makes Q positive definite; the proof does not apply.
  const core::LinearLagrangianSystem s(oneDof(1.0, 0.0, 1.0));
  const auto r = proofs_checks::checkProposition2(s, {});
  BOOST_TEST((r.status == proofs_checks::CheckStatus::Fail));
  BOOST_TEST(r.figures.at("Q_positive_definite") == 0.0);
}
