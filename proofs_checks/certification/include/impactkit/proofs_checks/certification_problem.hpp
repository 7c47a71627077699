#pragma once
/// \file
/// \brief CertificationProblem: what `impactkit certify` certifies, i.e. a system's (M, W), an
/// impact law with its restitution vector, the closed sets J, and the domain of pre-impact
/// constraint velocities (switched, eq. 23, or geometric, gamma- <= 0).

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <string>
#include <vector>

#include "impactkit/laws/contact_set.hpp"
#include "impactkit/laws/errors.hpp"
#include "impactkit/laws/impact_law.hpp"

namespace impactkit::proofs_checks {

/// Where the pre-impact constraint velocities gamma- of the closed contacts may lie.
///  - Switched: all of R^m. The slave's switched kinematic constraints (eq. 21, 23) close a
///    contact whatever its velocity, so monotonicity must hold on the whole space.
///  - Geometric: gamma-_i <= 0 for every closed contact i in J (eq. 22): a closed geometric
///    contact is only hit by approaching bodies. Open contacts (g_i > 0) may have any velocity.
enum class CertificationDomain { Switched, Geometric };

[[nodiscard]] std::string toString(CertificationDomain domain);
/// "switched" | "geometric"; throws laws::InputError (with `field`) naming the value otherwise.
[[nodiscard]] CertificationDomain certificationDomainFromString(const std::string& name,
                                                                const std::string& field = {});

/// A validated certification problem. M = L_M L_M^T and G = W^T M^-1 W = L_G L_G^T are
/// factorized once; nothing is ever inverted explicitly.
class CertificationProblem {
 public:
  /// Throws std::invalid_argument naming the field: M not SPD or not square, W not f x m of full
  /// column rank (G not SPD), restitution invalid (laws::validateImpactLaw), a closed set empty
  /// or naming a missing contact, no closed set.
  CertificationProblem(Eigen::MatrixXd M, Eigen::MatrixXd W, laws::ImpactLaw law,
                       CertificationDomain domain, std::vector<laws::ContactSet> closed_sets);

  /// Every nonempty subset of {0..m-1}, in increasing bitmask order (`--all-subsets`).
  [[nodiscard]] static std::vector<laws::ContactSet> allNonemptySubsets(int m);

  /// The same problem with another restitution vector (margin, sweep); re-validates it.
  [[nodiscard]] CertificationProblem withRestitution(const Eigen::VectorXd& restitution) const;

  [[nodiscard]] const Eigen::MatrixXd& M() const { return M_; }
  [[nodiscard]] const Eigen::MatrixXd& W() const { return W_; }
  [[nodiscard]] const Eigen::MatrixXd& G() const { return G_; }
  [[nodiscard]] const Eigen::MatrixXd& massInverseW() const { return Minv_W_; }
  [[nodiscard]] const Eigen::LLT<Eigen::MatrixXd>& massFactor() const { return M_llt_; }
  [[nodiscard]] const Eigen::LLT<Eigen::MatrixXd>& delassusFactor() const { return G_llt_; }
  [[nodiscard]] const laws::ImpactLaw& law() const { return law_; }
  [[nodiscard]] CertificationDomain domain() const { return domain_; }
  [[nodiscard]] const std::vector<laws::ContactSet>& closedSets() const { return closed_sets_; }
  [[nodiscard]] int contacts() const { return static_cast<int>(W_.cols()); }
  [[nodiscard]] int dofs() const { return static_cast<int>(M_.rows()); }

  /// |x|_{G^-1} = |L_G^-1 x|.
  [[nodiscard]] double normGInverse(const Eigen::Ref<const Eigen::VectorXd>& x) const;
  /// |v|_M = |L_M^T v|.
  [[nodiscard]] double normM(const Eigen::Ref<const Eigen::VectorXd>& v) const;
  /// Largest normalised coupling max_{i != j} |G_ij| / sqrt(G_ii G_jj) (0 for one contact).
  [[nodiscard]] double normalisedCoupling() const;

 private:
  Eigen::MatrixXd M_;
  Eigen::MatrixXd W_;
  Eigen::LLT<Eigen::MatrixXd> M_llt_;
  Eigen::MatrixXd Minv_W_;
  Eigen::MatrixXd G_;
  Eigen::LLT<Eigen::MatrixXd> G_llt_;
  laws::ImpactLaw law_;
  CertificationDomain domain_;
  std::vector<laws::ContactSet> closed_sets_;
};

}  // namespace impactkit::proofs_checks
