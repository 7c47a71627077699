#pragma once
/// \file
/// \brief One impact of a system's law, evaluated and checked as `impactkit impact` and the
/// Python module's impact() report it: the outcome of eqs. 12-14 (Lambda, gamma+, and for
/// Poisson its compression and expansion parts), the constraint kinetic energies T- and T+
/// (whose difference is eq. 15's), and whether gamma+ is kinematically consistent.

#include <Eigen/Core>
#include <optional>
#include <vector>

#include "impactkit/core/model/linear_lagrangian_system.hpp"
#include "impactkit/laws/impact_law.hpp"

namespace impactkit::core {

struct SingleImpactRequest {
  laws::ImpactLaw law;          ///< the law applied (the system's, or overridden)
  Eigen::VectorXd gamma_minus;  ///< pre-impact constraint velocities, m entries
  /// The closed contacts (indices 0..m-1); none: all.
  std::optional<std::vector<int>> closed;
  /// gamma+_j >= -consistency_tolerance * max(|gamma-|_inf, 1) counts as consistent: round-off
  /// is ~1e-15, and beyond 1e-3 a penetrating post-impact velocity would pass.
  double consistency_tolerance = 1e-12;
};

struct SingleImpact {
  laws::ImpactLaw law;
  laws::ContactSet closed;
  laws::ImpactOutcome outcome;
  double T_minus = 0.0;  ///< 1/2 gamma-^T G^-1 gamma- (from the factor of G)
  double T_plus = 0.0;   ///< 1/2 gamma+^T G^-1 gamma+
  bool kinematically_consistent = true;
};

/// Validates (laws::InputError: "impact.consistency_tolerance" unless in [0, 1e-3],
/// "impact.restitution" for the law, "impact.gamma_minus" unless m finite entries,
/// "impact.closed" for a contact that does not exist) and evaluates.
[[nodiscard]] SingleImpact evaluateImpact(const LinearLagrangianSystem& system,
                                          const SingleImpactRequest& request);

}  // namespace impactkit::core
