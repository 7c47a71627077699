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

  /// One column (finite gamma_J[0..k-1]): Lambda_J and gamma+_J (k entries each), inline for
  /// callers that fuse the impact with their own loop over the columns.
  inline void column(const double* gamma_J, double* Lambda_J, double* gamma_plus_J) const {
    const double q1 = gamma_J[0];
    if (k_ == 1) {
      const double L = q1 < 0.0 ? -c1_ * q1 : 0.0;  // both laws: (1 + e) max(0, -gamma / G_ii)
      Lambda_J[0] = L;
      gamma_plus_J[0] = q1 + g11_ * L;
      return;
    }
    const double q2 = gamma_J[1];
    double L1, L2;
    if (kind_ == ImpactLawKind::Poisson) {
      double c1, c2, z1, z2;
      solve2(q1, q2, c1, c2);  // compression, eq. 13
      const double gc1 = q1 + g11_ * c1 + g12_ * c2, gc2 = q2 + g12_ * c1 + g22_ * c2;
      const double ec1 = e1_ * c1, ec2 = e2_ * c2;
      solve2(gc1 + g11_ * ec1 + g12_ * ec2, gc2 + g12_ * ec1 + g22_ * ec2, z1, z2);  // eq. 14
      L1 = c1 + z1 + ec1;
      L2 = c2 + z2 + ec2;
    } else {
      solve2((1.0 + e1_) * q1, (1.0 + e2_) * q2, L1, L2);  // eq. 12
    }
    Lambda_J[0] = L1;
    Lambda_J[1] = L2;
    gamma_plus_J[0] = q1 + g11_ * L1 + g12_ * L2;
    gamma_plus_J[1] = q2 + g12_ * L1 + g22_ * L2;
  }

 private:
  // 0 <= z ⊥ G_JJ z + q >= 0 (2 x 2 SPD, unique solution): the first admissible active set of
  // {}, {1}, {2}, {1, 2} (the full set's solution clipped at 0 against round-off).
  inline void solve2(double q1, double q2, double& z1, double& z2) const {
    // Every candidate is computed and the admissible one selected without branches (the active
    // sets of an ensemble's columns are mixed, so branches would mispredict).
    const double a = -q1 * inv_g11_;   // {1}
    const double b = -q2 * inv_g22_;   // {2}
    const double y1 = -q1 * inv_l11_;  // {1, 2}: G_JJ z = -q by the factor L L^T
    const double y2 = (-q2 - l21_ * y1) * inv_l22_;
    const double f2 = y2 * inv_l22_;
    const double f1 = (y1 - l21_ * f2) * inv_l11_;
    const bool s0 = q1 >= 0.0 && q2 >= 0.0;
    const bool s1 = a >= 0.0 && q2 + g12_ * a >= 0.0;
    const bool s2 = b >= 0.0 && q1 + g12_ * b >= 0.0;
    const double full1 = f1 > 0.0 ? f1 : 0.0, full2 = f2 > 0.0 ? f2 : 0.0;
    z1 = s0 ? 0.0 : (s1 ? a : (s2 ? 0.0 : full1));
    z2 = s0 ? 0.0 : (s1 ? 0.0 : (s2 ? b : full2));
  }

  ImpactLawKind kind_;
  int k_ = 0;
  double g11_ = 0, g12_ = 0, g22_ = 0;  // G_JJ
  double l11_ = 0, l21_ = 0, l22_ = 0;  // its Cholesky factor
  double e1_ = 0, e2_ = 0;              // restitution on J
  double c1_ = 0;                       // (1 + e_1) / G_11
  double inv_g11_ = 0, inv_g22_ = 0;    // 1 / G_aa (the one-contact closed forms)
  double inv_l11_ = 0, inv_l22_ = 0;    // 1 / L_aa (the factor's diagonal)
};

}  // namespace impactkit::laws
