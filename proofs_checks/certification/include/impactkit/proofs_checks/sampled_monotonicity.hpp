#pragma once
/// \file
/// \brief Sampled monotonicity (eqs. 18, 23) and sampled non-expansivity of S and Z
/// (Proposition 1, eqs. 19-20) over seeded random pairs of pre-impact velocities.
///
/// Each pair (gamma1-, gamma2-) is drawn in the domain (switched: [-1, 1]^m; geometric:
/// [-1, 0] on the closed contacts) either far apart (independent draws) or nearby
/// (gamma2- = gamma1- + near_distance * d, d a random unit vector, a component leaving the
/// geometric domain mirrored). Nearby pairs inside one
/// piece measure that piece's norm in direction d, so the sampled maxima approach the exact
/// constants from below as the number of pairs grows; far pairs probe across pieces. For Z the
/// generalized velocities are u = xi + M^-1 W G^-1 (gamma - W^T xi) (so that W^T u = gamma),
/// with xi uniform in [-1, 1]^f: every u in the domain is reachable. Pairs go round-robin
/// over the closed sets. Reproducible: one std::mt19937_64 seeded with `seed`.

#include <atomic>
#include <cstdint>

#include "impactkit/proofs_checks/certification_problem.hpp"
#include "impactkit/proofs_checks/monotonicity_pair.hpp"

namespace impactkit::proofs_checks {

struct SampledOptions {
  int samples = 100000;         ///< number of pairs
  std::uint64_t seed = 1;       ///< seed of the std::mt19937_64
  double near_fraction = 0.5;   ///< share of nearby pairs, in [0, 1]
  double near_distance = 1e-3;  ///< step of a nearby pair (velocities are O(1))
  /// Polled before every pair (null: never): set, StudyInterrupted is thrown.
  const std::atomic<bool>* stop = nullptr;
};

struct SampledResult {
  int samples = 0;
  std::uint64_t seed = 0;
  double max_ratio_S = 0.0;  ///< max |S(g1) - S(g2)|_{G^-1} / |g1 - g2|_{G^-1}
  double max_ratio_Z = 0.0;  ///< max |Z(u1) - Z(u2)|_M / |u1 - u2|_M
  /// max (Lambda1 - Lambda2)^T (gamma_bar1 - gamma_bar2) / |g1 - g2|^2_{G^-1} (monotone: <= 0)
  double max_monotonicity = 0.0;
  MonotonicityPair worst_S;             ///< the pair attaining max_ratio_S
  MonotonicityPair worst_monotonicity;  ///< the pair attaining max_monotonicity
};

/// Throws std::invalid_argument naming the option for samples < 1, a fraction outside [0, 1] or
/// a non-positive distance.
[[nodiscard]] SampledResult sampleMonotonicity(const CertificationProblem& problem,
                                               const SampledOptions& options = {});

}  // namespace impactkit::proofs_checks
