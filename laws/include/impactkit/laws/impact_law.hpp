#pragma once
/// \file
/// \brief The generalized Newton (eq. 12) and generalized Poisson (eqs. 13-14) impact laws for
/// perfect unilateral constraints, in constraint space, for any number of contacts.
///
/// Constraint-space form. With the Delassus matrix G = W^T M^-1 W (eq. 19) and the impact
/// equation M(u+ - u-) = W Lambda (eq. 3), the constraint velocities gamma = W^T u (eq. 4) jump by
///     gamma+ = gamma- + G Lambda.
/// Only closed contacts (the set J) carry impulse: Lambda_i = 0 for i not in J. Open contacts'
/// velocities still change through the coupling G_iJ.
///  - Newton (eq. 12): 0 <= Lambda_J ⊥ xi_J = gamma+_J + E gamma-_J >= 0, i.e. the LCP
///    (G_JJ, (I + E) gamma-_J) in Lambda_J.
///  - Poisson compression (eq. 13): 0 <= Lambda^C_J ⊥ gamma^C_J >= 0, the LCP (G_JJ, gamma-_J);
///    expansion (eq. 14): 0 <= Lambda^E_J - E Lambda^C_J ⊥ gamma+_J >= 0, the LCP in
///    z = Lambda^E_J - E Lambda^C_J with vector gamma^C_J + G_JJ E Lambda^C_J.
/// E = diag(restitution). Every LCP is solved exactly (lcp.hpp); a failure throws LcpError.

#include <Eigen/Core>
#include <array>
#include <string>

#include "impactkit/laws/contact_set.hpp"
#include "impactkit/laws/enum_names.hpp"
#include "impactkit/laws/lcp.hpp"

namespace impactkit::laws {

enum class ImpactLawKind { Newton, Poisson };

/// The names of ImpactLawKind (enum_names.hpp).
constexpr auto enumNames(ImpactLawKind) {
  return std::array{EnumName<ImpactLawKind>{ImpactLawKind::Newton, "newton"},
                    EnumName<ImpactLawKind>{ImpactLawKind::Poisson, "poisson"}};
}

[[nodiscard]] std::string toString(ImpactLawKind kind);
/// "newton" | "poisson"; throws InputError (with `field`, may be empty) otherwise.
[[nodiscard]] ImpactLawKind impactLawKindFromString(const std::string& name,
                                                    const std::string& field = {});

/// An impact law: its kind and one restitution coefficient per contact, each in [0, 1]
/// (Newtonian coefficients for Newton, eq. 11; Poisson coefficients for Poisson, eq. 14).
struct ImpactLaw {
  ImpactLawKind kind = ImpactLawKind::Poisson;
  Eigen::VectorXd restitution;
};

/// Throws std::invalid_argument (naming the entry) unless every coefficient is finite and in
/// [0, 1] and there are `contacts` of them.
void validateImpactLaw(const ImpactLaw& law, int contacts);

/// Everything an impact produces, in constraint space, for all m contacts.
struct ImpactOutcome {
  Eigen::VectorXd Lambda;      ///< total impulse (zero on open contacts), eq. 3
  Eigen::VectorXd gamma_plus;  ///< post-impact constraint velocities
  // Poisson only (empty for Newton):
  Eigen::VectorXd Lambda_C;               ///< compression impulse, eq. 13
  Eigen::VectorXd Lambda_E;               ///< expansion impulse, eq. 14
  Eigen::VectorXd gamma_C;                ///< constraint velocities after compression, eq. 13
  double complementarity_residual = 0.0;  ///< largest relative LCP residual of the solves
};

/// Reusable scratch storage: pass the same workspace to repeated impacts of one size to avoid
/// every heap allocation (together with a reused ImpactOutcome) for m <= 8.
struct ImpactWorkspace {
  Eigen::MatrixXd G_JJ;
  Eigen::VectorXd q_J;
  LcpSolution lcp;
};

/// Generalized Newton impact (eq. 12) on the closed set `closed`.
void newtonImpact(const Eigen::Ref<const Eigen::MatrixXd>& G,
                  const Eigen::Ref<const Eigen::VectorXd>& restitution,
                  const Eigen::Ref<const Eigen::VectorXd>& gamma_minus, const ContactSet& closed,
                  ImpactOutcome& out, ImpactWorkspace& ws, const LcpOptions& lcp = {});

/// Generalized Poisson impact (eqs. 13-14) on the closed set `closed`.
void poissonImpact(const Eigen::Ref<const Eigen::MatrixXd>& G,
                   const Eigen::Ref<const Eigen::VectorXd>& restitution,
                   const Eigen::Ref<const Eigen::VectorXd>& gamma_minus, const ContactSet& closed,
                   ImpactOutcome& out, ImpactWorkspace& ws, const LcpOptions& lcp = {});

/// Dispatches on law.kind.
void applyImpactLaw(const ImpactLaw& law, const Eigen::Ref<const Eigen::MatrixXd>& G,
                    const Eigen::Ref<const Eigen::VectorXd>& gamma_minus, const ContactSet& closed,
                    ImpactOutcome& out, ImpactWorkspace& ws, const LcpOptions& lcp = {});

/// Convenience overload that allocates.
[[nodiscard]] ImpactOutcome applyImpactLaw(const ImpactLaw& law,
                                           const Eigen::Ref<const Eigen::MatrixXd>& G,
                                           const Eigen::Ref<const Eigen::VectorXd>& gamma_minus,
                                           const ContactSet& closed, const LcpOptions& lcp = {});

}  // namespace impactkit::laws
