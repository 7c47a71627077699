#include "impactkit/proofs_checks/certification_problem.hpp"

#include <cmath>
#include <stdexcept>

namespace impactkit::proofs_checks {

std::string toString(CertificationDomain domain) {
  return domain == CertificationDomain::Switched ? "switched" : "geometric";
}

CertificationDomain certificationDomainFromString(const std::string& name,
                                                  const std::string& field) {
  if (name == "switched") return CertificationDomain::Switched;
  if (name == "geometric") return CertificationDomain::Geometric;
  throw laws::InputError(field, "unknown domain '" + name + "' (expected switched or geometric)");
}

CertificationProblem::CertificationProblem(Eigen::MatrixXd M, Eigen::MatrixXd W,
                                           laws::ImpactLaw law, CertificationDomain domain,
                                           std::vector<laws::ContactSet> closed_sets)
    : M_(std::move(M)),
      W_(std::move(W)),
      law_(std::move(law)),
      domain_(domain),
      closed_sets_(std::move(closed_sets)) {
  if (M_.rows() != M_.cols() || M_.rows() == 0) {
    throw std::invalid_argument("M: must be a nonempty square matrix, got " +
                                std::to_string(M_.rows()) + "x" + std::to_string(M_.cols()));
  }
  if (W_.rows() != M_.rows() || W_.cols() == 0) {
    throw std::invalid_argument("W: must be " + std::to_string(M_.rows()) +
                                " x m with m >= 1, got " + std::to_string(W_.rows()) + "x" +
                                std::to_string(W_.cols()));
  }
  if (!M_.allFinite() || !W_.allFinite()) throw std::invalid_argument("M, W: non-finite entry");
  M_llt_.compute(M_);
  if (M_llt_.info() != Eigen::Success) throw std::invalid_argument("M: not positive definite");
  Minv_W_ = M_llt_.solve(W_);
  G_ = W_.transpose() * Minv_W_;
  G_ = 0.5 * (G_ + G_.transpose()).eval();  // symmetric to the last bit
  G_llt_.compute(G_);
  if (G_llt_.info() != Eigen::Success) {
    throw std::invalid_argument(
        "W: Delassus matrix G = W^T M^-1 W is not positive definite "
        "(W lacks full column rank)");
  }
  laws::validateImpactLaw(law_, contacts());
  if (closed_sets_.empty()) throw std::invalid_argument("closed: no closed set to certify");
  for (const auto& J : closed_sets_) {
    if (J.empty()) throw std::invalid_argument("closed: an empty closed set has no impact");
    if (J.requiredContacts() > contacts()) {
      throw std::invalid_argument("closed: set " + J.toString() +
                                  " names a contact >= " + std::to_string(contacts()));
    }
  }
}

std::vector<laws::ContactSet> CertificationProblem::allNonemptySubsets(int m) {
  if (m < 1 || m > 20) throw std::invalid_argument("all-subsets: m must be in 1..20");
  std::vector<laws::ContactSet> sets;
  for (unsigned mask = 1; mask < (1u << m); ++mask) {
    std::vector<int> idx;
    for (int i = 0; i < m; ++i) {
      if (mask & (1u << i)) idx.push_back(i);
    }
    sets.emplace_back(std::move(idx));
  }
  return sets;
}

CertificationProblem CertificationProblem::withRestitution(
    const Eigen::VectorXd& restitution) const {
  laws::ImpactLaw law = law_;
  law.restitution = restitution;
  return CertificationProblem(M_, W_, law, domain_, closed_sets_);
}

double CertificationProblem::normGInverse(const Eigen::Ref<const Eigen::VectorXd>& x) const {
  return G_llt_.matrixL().solve(x).norm();
}

double CertificationProblem::normM(const Eigen::Ref<const Eigen::VectorXd>& v) const {
  return (M_llt_.matrixU() * v).norm();
}

double CertificationProblem::normalisedCoupling() const {
  double c = 0.0;
  for (int i = 0; i < contacts(); ++i) {
    for (int j = 0; j < contacts(); ++j) {
      if (i != j) c = std::max(c, std::abs(G_(i, j)) / std::sqrt(G_(i, i) * G_(j, j)));
    }
  }
  return c;
}

}  // namespace impactkit::proofs_checks
