#pragma once
/// \file
/// \brief Proposition 2 (boundedness of the master's solutions): the constants of its proof,
/// computed for a given system, and master trajectories checked against the invariant set.
///
/// With q_r = -M^-1 W G^-1 g_r and V(q, u) = 1/2 |(q - q_r, u)|_P^2, P = [K, aM; aM, M]:
///  - P > 0 if a^2 < c1^2 = lambda_min(K) / lambda_max(M);
///  - Q = [aK, aC/2; aC^T/2, C - aM] > 0 if 0 < a < c2 = lambda_min(Cs) / (lambda_max(M) +
///    lambda_max(Cs)^2 / lambda_min(K)), Cs the symmetric part of C;
///  - eq. 44: V' <= -lambda_min(Q)(|q|^2 + |u|^2) + b1 |q| + b2 |u| + b3 with b1 = a(|K q_r| +
///    f_max), b2 = |(K - a C^T) q_r| + f_max, b3 = a |q_r| f_max, so V' < 0 for |q| + |u| >
///    delta_1;
///  - delta_2 >= max V over |q| + |u| <= delta_1; {V <= delta_2} is compact positively invariant.
/// This file states how delta_1 and delta_2 are bounded (proposition2_bounds.cpp).

#include <cstdint>

#include "impactkit/core/model/linear_lagrangian_system.hpp"
#include "impactkit/proofs_checks/check_result.hpp"

namespace impactkit::proofs_checks {

struct Proposition2Constants {
  double c1 = 0.0, c2 = 0.0;
  double alpha = 0.0;  ///< chosen as alpha_fraction * min(c1, c2)
  bool P_positive_definite = false, Q_positive_definite = false;
  double lambda_min_Q = 0.0, lambda_max_P = 0.0;
  double f_max = 0.0;
  double b1 = 0.0, b2 = 0.0, b3 = 0.0;
  double delta1 = 0.0, delta2 = 0.0;
  Eigen::VectorXd q_r;
};

/// The constants of the proof; alpha = alpha_fraction * min(c1, c2), alpha_fraction in (0, 1).
[[nodiscard]] Proposition2Constants proposition2Constants(
    const core::LinearLagrangianSystem& system, double alpha_fraction = 0.5);

/// V(q, u) = 1/2 |(q - q_r, u)|_P^2 for the constants c.
[[nodiscard]] double proposition2Lyapunov(const core::LinearLagrangianSystem& system,
                                          const Proposition2Constants& c,
                                          const Eigen::Ref<const Eigen::VectorXd>& q,
                                          const Eigen::Ref<const Eigen::VectorXd>& u);

struct Proposition2Options {
  int trajectories = 8;  ///< random master initial states (admissible: g >= 0)
  double t_end = 200.0;  ///< horizon of each
  double spread = 5.0;   ///< initial states drawn with |q - q*|, |u| up to spread (q* admissible)
  std::uint64_t seed = 1;
  double alpha_fraction = 0.5;
};

/// The check `proposition2_bounds`: P, Q > 0 at the chosen alpha, and every master trajectory
/// enters {V <= delta_2} and stays in it (checked on the output grid and at events).
[[nodiscard]] CheckResult checkProposition2(const core::LinearLagrangianSystem& system,
                                            const Proposition2Options& options = {});

}  // namespace impactkit::proofs_checks
