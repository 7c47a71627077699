#pragma once
/// \file
/// \brief The three kinds of perfect unilateral constraints of Section 3 and Definition 2.

#include <Eigen/Core>
#include <array>
#include <string>
#include <vector>

#include "impactkit/laws/contact_set.hpp"
#include "impactkit/laws/enum_names.hpp"

namespace impactkit::laws {

/// Section 3: which quantity a unilateral constraint restricts.
enum class ConstraintKind {
  Kinematic,          ///< gamma_i >= 0 always (one-way clutch), eq. 6
  SwitchedKinematic,  ///< gamma_i >= 0 while chi_i(t) = 1, free otherwise, eq. 7 (the slave)
  Geometric           ///< g_i >= 0 (Signorini), eqs. 8-9 (the master)
};

/// The names of ConstraintKind (enum_names.hpp).
constexpr auto enumNames(ConstraintKind) {
  return std::array{
      EnumName<ConstraintKind>{ConstraintKind::Kinematic, "kinematic"},
      EnumName<ConstraintKind>{ConstraintKind::SwitchedKinematic, "switched-kinematic"},
      EnumName<ConstraintKind>{ConstraintKind::Geometric, "geometric"}};
}

[[nodiscard]] std::string toString(ConstraintKind kind);

/// Definition 2 (eq. 10): chi_i = 1 iff g_i = 0. A computed gap is never exactly zero, so
/// "g_i = 0" means |g_i| <= gap_tolerance (the caller's integrator tolerance on positions).
[[nodiscard]] std::vector<bool> chiGeneratedByGap(const Eigen::Ref<const Eigen::VectorXd>& g,
                                                  double gap_tolerance);

/// The contacts on which the force and impact laws act (the closed set J), for each kind:
/// all contacts for Kinematic; {i : chi_i} for SwitchedKinematic; {i : |g_i| <= tol} for Geometric.
[[nodiscard]] ContactSet activeContacts(ConstraintKind kind, int contacts,
                                        const std::vector<bool>& chi,
                                        const Eigen::Ref<const Eigen::VectorXd>& g,
                                        double gap_tolerance);

}  // namespace impactkit::laws
