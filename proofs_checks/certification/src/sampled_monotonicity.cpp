#include "impactkit/proofs_checks/sampled_monotonicity.hpp"

#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>

#include "impactkit/laws/impact_map.hpp"
#include "impactkit/proofs_checks/study_interrupted.hpp"

namespace impactkit::proofs_checks {

SampledResult sampleMonotonicity(const CertificationProblem& problem,
                                 const SampledOptions& options) {
  if (options.samples < 1) throw std::invalid_argument("samples: must be >= 1");
  if (!(options.near_fraction >= 0.0 && options.near_fraction <= 1.0)) {
    throw std::invalid_argument("near_fraction: must be in [0, 1]");
  }
  if (!(options.near_distance > 0.0)) throw std::invalid_argument("near_distance: must be > 0");
  const int m = problem.contacts();
  const int f = problem.dofs();
  const auto& sets = problem.closedSets();
  const bool geometric = problem.domain() == CertificationDomain::Geometric;
  const auto& G_llt = problem.delassusFactor();
  const auto& MinvW = problem.massInverseW();
  const auto& W = problem.W();
  const Eigen::MatrixXd U_M = problem.massFactor().matrixU();  // |v|_M = |U_M v|

  std::mt19937_64 rng(options.seed);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  std::uniform_real_distribution<double> coin(0.0, 1.0);

  // Preallocated storage: the loop allocates nothing for m <= 8.
  Eigen::VectorXd g1(m), g2(m), dg(m), dgp(m), xi1(f), xi2(f), u1(f), u2(f), du(f), dz(f);
  Eigen::VectorXd tm(m), tf(f);
  laws::ImpactOutcome o1, o2;
  laws::ImpactWorkspace ws;

  SampledResult r;
  r.samples = options.samples;
  r.seed = options.seed;
  r.max_ratio_S = -std::numeric_limits<double>::infinity();
  r.max_ratio_Z = r.max_ratio_S;
  r.max_monotonicity = r.max_ratio_S;
  std::size_t worst_S_set = 0, worst_mono_set = 0;
  Eigen::VectorXd worst_S_1, worst_S_2, worst_mono_1, worst_mono_2;

  // A uniformly random direction: uniform in the cube, normalised (the cube's bias towards its
  // diagonals does not matter here, every direction has positive density).
  auto randomUnit = [&](Eigen::VectorXd& d) {
    double n2 = 0.0;
    do {
      for (Eigen::Index i = 0; i < d.size(); ++i) d(i) = unit(rng);
      n2 = d.squaredNorm();
    } while (n2 < 1e-4);
    d /= std::sqrt(n2);
  };
  // u = xi + M^-1 W G^-1 (gamma - W^T xi).
  auto lift = [&](const Eigen::VectorXd& gamma, const Eigen::VectorXd& xi, Eigen::VectorXd& u) {
    tm.noalias() = gamma - W.transpose() * xi;
    G_llt.solveInPlace(tm);
    u.noalias() = MinvW * tm;
    u += xi;
  };

  for (int s = 0; s < options.samples; ++s) {
    throwIfStopped(options.stop, "sampled monotonicity");
    const std::size_t set = static_cast<std::size_t>(s) % sets.size();
    const auto& J = sets[set];
    for (int i = 0; i < m; ++i) g1(i) = unit(rng);
    for (int i = 0; i < f; ++i) xi1(i) = unit(rng);
    if (geometric) {
      for (int j : J) g1(j) = -std::abs(g1(j));
    }
    const bool near = coin(rng) < options.near_fraction;
    if (near) {
      // gamma2 = gamma1 + delta d with |d| = 1 exactly, so that the round-off of the ratio,
      // ~ eps_machine |gamma| / |dgamma|, stays ~1e-13; a component that would leave the
      // geometric domain is mirrored (d_j -> -d_j), keeping |dgamma| = delta.
      randomUnit(dg);
      g2 = g1 + options.near_distance * dg;
      if (geometric) {
        for (int j : J) {
          if (g2(j) > 0.0) g2(j) = g1(j) - options.near_distance * dg(j);
        }
      }
      randomUnit(du);
      xi2 = xi1 + options.near_distance * du;
    } else {
      do {
        for (int i = 0; i < m; ++i) g2(i) = unit(rng);
        if (geometric) {
          for (int j : J) g2(j) = -std::abs(g2(j));
        }
      } while ((g1 - g2).squaredNorm() == 0.0);
      for (int i = 0; i < f; ++i) xi2(i) = unit(rng);
    }
    dg = g1 - g2;

    laws::applyImpactLaw(problem.law(), problem.G(), g1, J, o1, ws);
    laws::applyImpactLaw(problem.law(), problem.G(), g2, J, o2, ws);
    // |.|_{G^-1} through L_G^-1.
    dgp = o1.gamma_plus - o2.gamma_plus;
    tm = dg;
    G_llt.matrixL().solveInPlace(tm);
    const double d_minus2 = tm.squaredNorm();
    tm = dgp;
    G_llt.matrixL().solveInPlace(tm);
    const double ratio_S = std::sqrt(tm.squaredNorm() / d_minus2);
    // Monotonicity product (eq. 23), computed from Lambda and gamma_bar, not from the ratio.
    const double product =
        (o1.Lambda - o2.Lambda).dot(0.5 * (o1.gamma_plus + g1 - o2.gamma_plus - g2));
    const double mono = product / d_minus2;
    // Z: u+ = u- + M^-1 W Lambda (eqs. 3, 20).
    lift(g1, xi1, u1);
    lift(g2, xi2, u2);
    du = u1 - u2;
    tf.noalias() = U_M * du;
    const double du_M = tf.norm();
    dz = du;
    dz.noalias() += MinvW * (o1.Lambda - o2.Lambda);
    tf.noalias() = U_M * dz;
    const double ratio_Z = tf.norm() / du_M;

    if (ratio_S > r.max_ratio_S) {
      r.max_ratio_S = ratio_S;
      worst_S_set = set;
      worst_S_1 = g1;
      worst_S_2 = g2;
    }
    if (mono > r.max_monotonicity) {
      r.max_monotonicity = mono;
      worst_mono_set = set;
      worst_mono_1 = g1;
      worst_mono_2 = g2;
    }
    if (std::isfinite(ratio_Z)) r.max_ratio_Z = std::max(r.max_ratio_Z, ratio_Z);
  }
  r.worst_S = evaluatePair(problem, sets[worst_S_set], worst_S_1, worst_S_2);
  r.worst_monotonicity = evaluatePair(problem, sets[worst_mono_set], worst_mono_1, worst_mono_2);
  return r;
}

}  // namespace impactkit::proofs_checks
