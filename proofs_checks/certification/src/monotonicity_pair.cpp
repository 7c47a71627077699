#include "impactkit/proofs_checks/monotonicity_pair.hpp"

#include <stdexcept>

#include "impactkit/laws/impact_map.hpp"

namespace impactkit::proofs_checks {

MonotonicityPair evaluatePair(const CertificationProblem& problem, const laws::ContactSet& closed,
                              const Eigen::VectorXd& gamma1_minus,
                              const Eigen::VectorXd& gamma2_minus, const laws::LcpOptions& lcp) {
  const double d_minus = problem.normGInverse(gamma1_minus - gamma2_minus);
  if (!(d_minus > 0.0)) throw std::invalid_argument("monotonicity pair: gamma1- equals gamma2-");
  const auto o1 = laws::applyImpactLaw(problem.law(), problem.G(), gamma1_minus, closed, lcp);
  const auto o2 = laws::applyImpactLaw(problem.law(), problem.G(), gamma2_minus, closed, lcp);
  const auto p1 = laws::dualPoint(gamma1_minus, o1);
  const auto p2 = laws::dualPoint(gamma2_minus, o2);
  MonotonicityPair pair;
  pair.closed = closed;
  pair.gamma1_minus = gamma1_minus;
  pair.gamma2_minus = gamma2_minus;
  pair.gamma1_plus = o1.gamma_plus;
  pair.gamma2_plus = o2.gamma_plus;
  pair.Lambda1 = o1.Lambda;
  pair.Lambda2 = o2.Lambda;
  pair.product = (p1.Lambda - p2.Lambda).dot(p1.gamma_bar - p2.gamma_bar);
  pair.normalised_product = pair.product / (d_minus * d_minus);
  pair.ratio = problem.normGInverse(o1.gamma_plus - o2.gamma_plus) / d_minus;
  return pair;
}

}  // namespace impactkit::proofs_checks
