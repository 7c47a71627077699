#include "impactkit/proofs_checks/proposition2_bounds.hpp"

#include <fmt/format.h>
#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

#include <cmath>
#include <random>

#include "impactkit/core/engine/master_simulation.hpp"

namespace impactkit::proofs_checks {
namespace {

double minEig(const Eigen::MatrixXd& A) {
  return Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(A, Eigen::EigenvaluesOnly)
      .eigenvalues()
      .minCoeff();
}
double maxEig(const Eigen::MatrixXd& A) {
  return Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(A, Eigen::EigenvaluesOnly)
      .eigenvalues()
      .maxCoeff();
}

}  // namespace

Proposition2Constants proposition2Constants(const core::LinearLagrangianSystem& s,
                                            double alpha_fraction) {
  if (!(alpha_fraction > 0.0 && alpha_fraction < 1.0)) {
    throw std::invalid_argument("proposition2: alpha_fraction must be in (0, 1)");
  }
  const auto& M = s.M();
  const auto& K = s.K();
  const auto& C = s.C();
  const Eigen::MatrixXd Cs = 0.5 * (C + C.transpose());
  const int f = s.dofs();
  Proposition2Constants c;
  c.c1 = std::sqrt(minEig(K) / maxEig(M));
  c.c2 = minEig(Cs) / (maxEig(M) + maxEig(Cs) * maxEig(Cs) / minEig(K));
  c.alpha = alpha_fraction * std::min(c.c1, c.c2);
  const double a = c.alpha;
  Eigen::MatrixXd P(2 * f, 2 * f), Q(2 * f, 2 * f);
  P << K, a * M, a * M, M;
  Q << a * K, 0.5 * a * C, 0.5 * a * C.transpose(), C - a * M;
  const Eigen::MatrixXd Qs = 0.5 * (Q + Q.transpose());
  c.P_positive_definite = Eigen::LLT<Eigen::MatrixXd>(P).info() == Eigen::Success;
  c.Q_positive_definite = Eigen::LLT<Eigen::MatrixXd>(Qs).info() == Eigen::Success;
  c.lambda_min_Q = minEig(Qs);
  c.lambda_max_P = maxEig(P);
  // q_r = -M^-1 W G^-1 g_r: W^T (q - q_r) = g for the autonomous part of the gap.
  c.q_r = -s.massInverseW() * s.delassusFactor().solve(s.g_r());
  c.f_max = s.forcing().bound();
  c.b1 = a * ((K * c.q_r).norm() + c.f_max);
  c.b2 = ((K - a * C.transpose()) * c.q_r).norm() + c.f_max;
  c.b3 = a * c.q_r.norm() * c.f_max;
  // With r = |q| + |u|: |q|^2 + |u|^2 >= r^2 / 2 and b1|q| + b2|u| <= max(b1, b2) r, so eq. 44
  // gives V' < 0 once lambda_min(Q) r^2 / 2 > max(b1, b2) r + b3, i.e. for r > delta_1:
  const double bm = std::max(c.b1, c.b2), l = c.lambda_min_Q;
  c.delta1 = l > 0 ? (bm + std::sqrt(bm * bm + 2.0 * l * c.b3)) / l : INFINITY;
  // On r <= delta_1: |q - q_r|^2 + |u|^2 <= (r + |q_r|)^2, so V <= lambda_max(P)/2 (delta_1 +
  // |q_r|)^2.
  c.delta2 = 0.5 * c.lambda_max_P * std::pow(c.delta1 + c.q_r.norm(), 2);
  return c;
}

double proposition2Lyapunov(const core::LinearLagrangianSystem& s, const Proposition2Constants& c,
                            const Eigen::Ref<const Eigen::VectorXd>& q,
                            const Eigen::Ref<const Eigen::VectorXd>& u) {
  const Eigen::VectorXd dq = q - c.q_r;
  return 0.5 * (dq.dot(s.K() * dq) + 2.0 * c.alpha * dq.dot(s.M() * u) + u.dot(s.M() * u));
}

CheckResult checkProposition2(const core::LinearLagrangianSystem& s, const Proposition2Options& o) {
  CheckResult r;
  r.name = "proposition2_bounds";
  r.claim =
      "Proposition 2: with a dissipative impact law and bounded forcing (A2), every master "
      "solution "
      "enters the compact set {V <= delta_2} of the proof and stays in it";
  const auto c = proposition2Constants(s, o.alpha_fraction);
  r.figures = {{"c1", c.c1},
               {"c2", c.c2},
               {"alpha", c.alpha},
               {"lambda_min_Q", c.lambda_min_Q},
               {"f_max", c.f_max},
               {"delta1", c.delta1},
               {"delta2", c.delta2},
               {"P_positive_definite", c.P_positive_definite ? 1.0 : 0.0},
               {"Q_positive_definite", c.Q_positive_definite ? 1.0 : 0.0}};
  if (!c.P_positive_definite || !c.Q_positive_definite) {
    r.status = CheckStatus::Fail;
    r.message = fmt::format("at alpha = {:.4g} (= {} min(c1, c2)) P or Q is not positive definite",
                            c.alpha, o.alpha_fraction);
    return r;
  }
  // Master trajectories from random admissible initial states.
  const int f = s.dofs();
  std::mt19937_64 rng(o.seed);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  const Eigen::VectorXd q_star =
      s.description().master ? s.description().master->q0 : Eigen::VectorXd(c.q_r);
  double worst_after_entry = 0.0, latest_entry = 0.0, max_V0 = 0.0;
  int entered = 0, ran = 0;
  for (int k = 0; k < o.trajectories; ++k) {
    core::InitialState init{q_star, Eigen::VectorXd::Zero(f)};
    for (int tries = 0; tries < 100; ++tries) {
      for (int i = 0; i < f; ++i) {
        init.q0(i) = q_star(i) + o.spread * unit(rng);
        init.u0(i) = o.spread * unit(rng);
      }
      if ((s.gap(init.q0, 0.0).array() >= 0.0).all()) break;
      init.q0 = q_star;  // fall back to the admissible centre with a random velocity
    }
    max_V0 = std::max(max_V0, proposition2Lyapunov(s, c, init.q0, init.u0));
    double entry = -1.0, worst = 0.0;
    core::RunHooks hooks;
    hooks.on_sample = [&](const core::Sample& smp) {
      const double V = proposition2Lyapunov(s, c, smp.q_m, smp.u_m);
      if (entry < 0 && V <= c.delta2) entry = smp.t;
      if (entry >= 0) worst = std::max(worst, V / c.delta2);
    };
    (void)core::simulateMaster(s, init, o.t_end, {}, hooks);
    ++ran;
    if (entry >= 0) {
      ++entered;
      latest_entry = std::max(latest_entry, entry);
      worst_after_entry = std::max(worst_after_entry, worst);
    }
  }
  r.figures["trajectories"] = ran;
  r.figures["entered"] = entered;
  r.figures["latest_entry_time"] = latest_entry;
  r.figures["max_V_over_delta2_after_entry"] = worst_after_entry;
  r.figures["max_V0_over_delta2"] = max_V0 / c.delta2;
  const bool pass = entered == ran && worst_after_entry <= 1.0;
  r.status = pass ? CheckStatus::Pass : CheckStatus::Fail;
  r.message = fmt::format(
      "alpha = {:.4g} in (0, min(c1, c2) = {:.4g}); delta_1 = {:.4g}, delta_2 = {:.4g}; {} of {} "
      "master "
      "trajectories entered {{V <= delta_2}} (latest at t = {:.3g} s) and stayed (max V/delta_2 "
      "after entry {:.3g})",
      c.alpha, std::min(c.c1, c.c2), c.delta1, c.delta2, entered, ran, latest_entry,
      worst_after_entry);
  return r;
}

}  // namespace impactkit::proofs_checks
