#pragma once
/// \file
/// \brief BatchedImpact: one impact law (generalized Newton, eq. 12, or Poisson, eqs. 13-14) on
/// one closed set J of one or two contacts, prepared once and applied to many pre-impact
/// constraint velocities gamma-_J at once (an ensemble of slaves at one master event).
///
/// With G_JJ SPD every LCP 0 <= z ⊥ G_JJ z + q >= 0 has exactly one solution, which is the
/// solution on one of the active sets {}, {1}, {2}, {1, 2}: the closed forms z_a = -q_a / G_aa
/// and z = -G_JJ^-1 q (Cholesky factor of G_JJ, prepared once) are tried in that order and the
/// first admissible one is taken. The same laws as applyImpactLaw (impact_law.hpp) to round-off;
/// larger closed sets go through applyImpactLaw.

#include <Eigen/Core>

#include "impactkit/laws/contact_set.hpp"
#include "impactkit/laws/impact_law.hpp"

namespace impactkit::laws {

class BatchedImpact {
 public:
  /// Closed sets this kernel handles (|J| = 1 or 2).
  [[nodiscard]] static bool supports(const ContactSet& closed) {
    return closed.size() == 1 || closed.size() == 2;
  }
  /// Prepares law, G_JJ and its factor. Throws std::invalid_argument if !supports(closed) or
  /// the sizes disagree, LcpError if G_JJ is not positive definite or not finite.
  BatchedImpact(const ImpactLaw& law, const Eigen::Ref<const Eigen::MatrixXd>& G,
                const ContactSet& closed);

  [[nodiscard]] int size() const { return k_; }
  /// For every column c of gamma_J (k x N: the pre-impact constraint velocities of the contacts
  /// of J, in J's order): the total impulse Lambda_J (k x N) and the post-impact velocities
  /// gamma+_J = gamma-_J + G_JJ Lambda_J (k x N). Columns with non-finite data give NaN.
  void apply(const Eigen::Ref<const Eigen::MatrixXd>& gamma_J, Eigen::Ref<Eigen::MatrixXd> Lambda_J,
             Eigen::Ref<Eigen::MatrixXd> gamma_plus_J) const;

 private:
  ImpactLawKind kind_;
  int k_ = 0;
  double g11_ = 0, g12_ = 0, g22_ = 0;  // G_JJ
  double l11_ = 0, l21_ = 0, l22_ = 0;  // its Cholesky factor
  double e1_ = 0, e2_ = 0;              // restitution on J
};

}  // namespace impactkit::laws
