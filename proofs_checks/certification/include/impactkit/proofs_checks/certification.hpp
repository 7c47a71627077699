#pragma once
/// \file
/// \brief The certification of maximal monotonicity of an impact law (Section 5): the exact
/// certificate, the sampled checks, and whether they agree with each other and with
/// Proposition 1.
///
/// The verdicts must agree: a sampled constant above an exact one, a sampled violation the exact
/// certificate missed, an exact counterexample the impact law does not reproduce, or L_Z off
/// Proposition 1's prediction is either a bug or a counterexample to the paper, and is reported
/// as a failed check, never hidden.
///
/// Sampling is one-sided: it can prove non-monotonicity (one violating pair) but never
/// monotonicity. When the exact certificate finds a violation that the samples miss (the
/// violating piece, or the set of expanding directions in it, is thin), the exact verdict is
/// still confirmed independently by its counterexample, recomputed by the impact law; the
/// miss is reported (sampling_missed_violation) as a warning, not as a disagreement.

#include <string>
#include <vector>

#include "impactkit/proofs_checks/certification_problem.hpp"
#include "impactkit/proofs_checks/exact_certificate.hpp"
#include "impactkit/proofs_checks/sampled_monotonicity.hpp"

namespace impactkit::proofs_checks {

struct CertificationOptions {
  ExactCertificateOptions exact;
  SampledOptions sampled;
  /// Sampled constants may exceed exact ones by this relative round-off only (floored at
  /// 1e-14 cond(G), since the G^-1 norms lose that much). The eq. 23 identity check is a
  /// gross-error check (a wrong Lambda or gamma+ breaks it at O(1)): max(1e-6, 1e-12 cond(G))
  /// relative to max(1, ratio^2), because a nearby pair (distance 1e-3) loses ~1e-13 |Lambda| /
  /// |dLambda| to cancellation.
  double agreement_tolerance = 1e-9;
};

/// One cross-check between methods.
struct AgreementCheck {
  std::string name;
  bool passed = false;
  std::string detail;  ///< the figures compared
};

struct Certification {
  ExactCertificate exact;
  SampledResult sampled;
  /// Sampled verdict: max ratio_S <= 1 + tol and max normalised product <= tol.
  bool sampled_monotone = false;
  std::vector<AgreementCheck> checks;
  bool agree = false;  ///< every check passed
  /// Exact: not monotone, sampled: no violating pair found (more samples may find one).
  bool sampling_missed_violation = false;
};

[[nodiscard]] Certification certify(const CertificationProblem& problem,
                                    const CertificationOptions& options = {});

/// The checks of `agree`, from already computed results (exposed for tests and reports).
[[nodiscard]] std::vector<AgreementCheck> agreementChecks(const CertificationProblem& problem,
                                                          const ExactCertificate& exact,
                                                          const SampledResult& sampled,
                                                          const CertificationOptions& options);

}  // namespace impactkit::proofs_checks
