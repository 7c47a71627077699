#pragma once
/// \file
/// \brief Fixtures shared by the certification tests (test_exact_certificate.cpp,
/// test_sampled_monotonicity.cpp): both law kinds and both domains to loop over, a
/// certification problem on all contacts, a system realising a prescribed Delassus matrix G
/// (eq. 19) and the symmetric 2x2 coupling used in the hand-derived cases.

#include <Eigen/Cholesky>
#include <Eigen/Core>

#include "impactkit/laws/contact_set.hpp"
#include "impactkit/laws/impact_law.hpp"
#include "impactkit/proofs_checks/certification_problem.hpp"

namespace impactkit::proofs_checks::test {

inline const laws::ImpactLawKind kKinds[] = {laws::ImpactLawKind::Newton,
                                             laws::ImpactLawKind::Poisson};
inline const CertificationDomain kDomains[] = {CertificationDomain::Switched,
                                               CertificationDomain::Geometric};

/// The certification problem of (M, W) under `kind` with restitution `eps`, every contact in one
/// closed set.
inline CertificationProblem problem(const Eigen::MatrixXd& M, const Eigen::MatrixXd& W,
                                    laws::ImpactLawKind kind, const Eigen::VectorXd& eps,
                                    CertificationDomain domain) {
  return CertificationProblem(M, W, laws::ImpactLaw{kind, eps}, domain,
                              {laws::ContactSet::all(static_cast<int>(W.cols()))});
}

/// M = I and W = L^T give G = W^T M^-1 W = L L^T: a system realising a prescribed Delassus
/// matrix with f = m.
inline Eigen::MatrixXd realisingW(const Eigen::MatrixXd& G) {
  return Eigen::MatrixXd(Eigen::LLT<Eigen::MatrixXd>(G).matrixU());
}

/// G = [1 c; c 1]: two contacts with coupling c (SPD for |c| < 1).
inline Eigen::MatrixXd coupled(double c) {
  return (Eigen::MatrixXd(2, 2) << 1.0, c, c, 1.0).finished();
}

}  // namespace impactkit::proofs_checks::test
