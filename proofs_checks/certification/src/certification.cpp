#include "impactkit/proofs_checks/certification.hpp"

#include <fmt/format.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>

namespace impactkit::proofs_checks {
namespace {

bool sampledMonotone(const SampledResult& s, const ExactCertificateOptions& o) {
  return s.max_ratio_S <= 1.0 + o.monotonicity_tolerance &&
         s.max_monotonicity <= o.monotonicity_tolerance;
}

}  // namespace

std::vector<AgreementCheck> agreementChecks(const CertificationProblem& problem,
                                            const ExactCertificate& exact,
                                            const SampledResult& sampled,
                                            const CertificationOptions& options) {
  // Round-off in the G^-1 norms grows with the condition number of G: every tolerance of a
  // comparison between methods is floored by a multiple of cond(G) eps_machine.
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(problem.G(), Eigen::EigenvaluesOnly);
  const double cond = eig.eigenvalues().maxCoeff() / eig.eigenvalues().minCoeff();
  const double tol = std::max(options.agreement_tolerance, 1e-14 * cond);
  const double identity_tol = std::max(1e-6, 1e-12 * cond);
  std::vector<AgreementCheck> checks;
  checks.push_back({"sampled ratio of S <= exact L_S",
                    sampled.max_ratio_S <= exact.L_S * (1.0 + tol),
                    fmt::format("sampled {:.12g}, exact {:.12g}", sampled.max_ratio_S, exact.L_S)});
  checks.push_back({"sampled ratio of Z <= exact L_Z",
                    sampled.max_ratio_Z <= exact.L_Z * (1.0 + tol),
                    fmt::format("sampled {:.12g}, exact {:.12g}", sampled.max_ratio_Z, exact.L_Z)});
  const bool sm = sampledMonotone(sampled, options.exact);
  // A sampled violation is a proof of non-monotonicity: the exact certificate must see it.
  checks.push_back({"a sampled violation is confirmed by the exact certificate",
                    sm || !exact.monotone,
                    fmt::format("sampled {}, exact {}", sm ? "monotone" : "not monotone",
                                exact.monotone ? "monotone" : "not monotone")});
  // The exact verdict "not monotone" is confirmed independently: the pair built inside the
  // worst piece, recomputed by laws::applyImpactLaw, violates eq. 23 and attains L_S.
  if (!exact.monotone && exact.counterexample) {
    const auto& ce = *exact.counterexample;
    checks.push_back({"the exact counterexample is confirmed by the impact law",
                      ce.product > 0.0 && std::abs(ce.ratio - exact.L_S) <= 1e-6 * exact.L_S,
                      fmt::format("product {:.6g} > 0, ratio {:.12g} vs L_S {:.12g}", ce.product,
                                  ce.ratio, exact.L_S)});
  }
  checks.push_back({problem.dofs() > problem.contacts() ? "Proposition 1: L_Z = max(1, L_S) (f > m)"
                                                        : "Proposition 1: L_Z = L_S (f = m)",
                    exact.proposition1_holds,
                    fmt::format("L_Z {:.12g}, predicted {:.12g}", exact.L_Z, exact.L_Z_predicted)});
  // Proof of Proposition 1: 2 (Lambda1-Lambda2)^T (bar1-bar2) = |dgamma+|^2 - |dgamma-|^2
  // (G^-1 norm), checked on the sampled pair with the largest ratio.
  const auto& w = sampled.worst_S;
  const double identity = (w.ratio * w.ratio - 1.0) / 2.0;
  checks.push_back(
      {"eq. 23 product = (ratio^2 - 1)/2 on the worst sampled pair",
       std::abs(w.normalised_product - identity) <= identity_tol * std::max(1.0, w.ratio * w.ratio),
       fmt::format("product {:.12g}, (ratio^2 - 1)/2 {:.12g}", w.normalised_product, identity)});
  return checks;
}

Certification certify(const CertificationProblem& problem, const CertificationOptions& options) {
  Certification c;
  ExactCertificateOptions exact = options.exact;
  exact.compute_Z = true;
  c.exact = certifyExactly(problem, exact);
  c.sampled = sampleMonotonicity(problem, options.sampled);
  c.sampled_monotone = sampledMonotone(c.sampled, options.exact);
  c.checks = agreementChecks(problem, c.exact, c.sampled, options);
  c.agree = std::all_of(c.checks.begin(), c.checks.end(), [](const auto& k) { return k.passed; });
  c.sampling_missed_violation = !c.exact.monotone && c.sampled_monotone;
  return c;
}

}  // namespace impactkit::proofs_checks
