#pragma once
/// \file
/// \brief Two impacts of the same law on the same closed set, and the figures monotonicity
/// (eq. 18 / 23) and non-expansivity (eq. 19) are judged by.
///
/// For pre-impact velocities gamma1-, gamma2- with impulses Lambda1, Lambda2 and mean velocities
/// gamma_bar = (gamma+ + gamma-)/2 (eq. 16), the impact map is monotone on the pair iff
///     product = (Lambda1 - Lambda2)^T (gamma_bar1 - gamma_bar2) <= 0          (eq. 23),
/// and by the proof of Proposition 1, 2 product = |dgamma+|^2_{G^-1} - |dgamma-|^2_{G^-1}, i.e.
/// iff ratio = |dgamma+|_{G^-1} / |dgamma-|_{G^-1} <= 1.

#include <Eigen/Core>

#include "impactkit/laws/contact_set.hpp"
#include "impactkit/laws/impact_law.hpp"
#include "impactkit/laws/lcp.hpp"
#include "impactkit/proofs_checks/certification_problem.hpp"

namespace impactkit::proofs_checks {

struct MonotonicityPair {
  laws::ContactSet closed;
  Eigen::VectorXd gamma1_minus, gamma2_minus;
  Eigen::VectorXd gamma1_plus, gamma2_plus;
  Eigen::VectorXd Lambda1, Lambda2;
  double product = 0.0;  ///< (Lambda1 - Lambda2)^T (gamma_bar1 - gamma_bar2), eq. 23
  /// product / |gamma1- - gamma2-|^2_{G^-1}: scale-free, equals (ratio^2 - 1) / 2.
  double normalised_product = 0.0;
  double ratio = 0.0;  ///< |gamma1+ - gamma2+|_{G^-1} / |gamma1- - gamma2-|_{G^-1}
};

/// Applies the problem's law (laws::applyImpactLaw) to both velocities on `closed` and fills
/// every figure. Throws std::invalid_argument if gamma1- = gamma2-.
[[nodiscard]] MonotonicityPair evaluatePair(const CertificationProblem& problem,
                                            const laws::ContactSet& closed,
                                            const Eigen::VectorXd& gamma1_minus,
                                            const Eigen::VectorXd& gamma2_minus,
                                            const laws::LcpOptions& lcp = {});

}  // namespace impactkit::proofs_checks
