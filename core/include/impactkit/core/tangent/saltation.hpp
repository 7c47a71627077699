#pragma once
/// \file
/// \brief Saltation matrices: the linearisation of the flow map across one event of the
/// event-driven engine (impact, capture into persistent contact, opening), docs/tangent.md.
///
/// The state is x = (q, u) (2f entries). Across an event at t* where the guard h(x, t) = 0 is
/// reached with rate hdot = h_x F- + h_t != 0 and the reset is x+ = R(x, t), a perturbation
/// dx- just before t* maps to dx+ = S dx- just after it (both compared at the same time) with
///     S = R_x + (F+ - R_x F- - R_t) h_x / hdot                                  (T1)
/// where F- = F_before(x-, t*) and F+ = F_after(x+, t*) are the vector fields of the modes
/// before and after. Every function below is (T1) with the event's R, h and fields.

#include <Eigen/Core>
#include <vector>

#include "impactkit/core/integrators/mode_flow.hpp"
#include "impactkit/core/model/linear_lagrangian_system.hpp"
#include "impactkit/laws/contact_set.hpp"
#include "impactkit/laws/impact_law.hpp"

namespace impactkit::core {

/// \brief The general saltation matrix (T1): S = R_x + (F+ - R_x F- - R_t) h_x / hdot.
/// Throws laws::NumericalError if hdot is 0 or not finite (a grazing event: not differentiable).
[[nodiscard]] Eigen::MatrixXd saltationMatrix(const Eigen::Ref<const Eigen::MatrixXd>& R_x,
                                              const Eigen::Ref<const Eigen::VectorXd>& R_t,
                                              const Eigen::Ref<const Eigen::VectorXd>& F_minus,
                                              const Eigen::Ref<const Eigen::VectorXd>& F_plus,
                                              const Eigen::Ref<const Eigen::RowVectorXd>& h_x,
                                              double hdot);

/// Why an event's map is not differentiable (bit flags; 0: differentiable).
enum TangentFlag : unsigned {
  kTangentDifferentiable = 0,
  /// An impact (or a touch) with |gamma_i-| below TangentOptions::grazing_tolerance times the
  /// run's velocity scale, a contact closed without an impact, or an opening whose contact
  /// force leaves zero with a rate below that tolerance: hdot ~ 0 in (T1).
  kTangentGrazing = 1u << 0,
  /// Two or more contacts reach their guards at one instant (or within
  /// TangentOptions::simultaneity_tolerance) and G couples them (directly, or through other
  /// contacts of the closed set): the outcome depends on their order, the flow map has a corner
  /// there. Simultaneous impacts on blocks G does not couple are not flagged.
  kTangentSimultaneous = 1u << 1,
  /// A complementarity pair of an impact LCP (or the contact-force LCP) has both members ~ 0:
  /// the active set changes under perturbation.
  kTangentLcpDegenerate = 1u << 2,
};

/// The impact law linearised with its LCP active sets held fixed: Lambda_J = D gamma-_J near
/// gamma-_J (Lambda is piecewise linear and positively homogeneous in gamma-).
///  - Newton (eq. 12), active set A = {a : Lambda_a > 0}: D_AA = -G_AA^-1 (I + E)_AA, 0 else.
///  - Poisson (eqs. 13-14), compression active set C, expansion active set X:
///    D = (I + E) D_C + D_X, D_C,CC = -G_CC^-1, D_X = -P_X (I + G_JJ (I + E) D_C)
///    with P_X the embedding of G_XX^-1 on the X rows and columns.
struct ImpactJacobian {
  laws::ContactSet closed;                  ///< the closed set J of the impact (the LCP's)
  Eigen::MatrixXd D;                        ///< |J| x |J|: dLambda_J / dgamma-_J
  unsigned flags = kTangentDifferentiable;  ///< kTangentLcpDegenerate if an active set is not
                                            ///< robust at `degeneracy_tolerance`
};

/// \brief dLambda_J/dgamma-_J of the law at (gamma-, outcome) with the active sets fixed (see
/// ImpactJacobian). `velocity_scale` (> 0) makes the degeneracy test relative: a pair (z_a, w_a)
/// is degenerate if both |w_a| and |G_aa z_a| are below degeneracy_tolerance * velocity_scale;
/// it is flagged only if the other branch (a in or out of the active set) changes D on the
/// admissible perturbations (dgamma-_a = 0 for the contacts `held` in persistent contact
/// before the impact: a stuck contact that G does not couple to the impact is degenerate but
/// harmless).
[[nodiscard]] ImpactJacobian impactLawJacobian(const laws::ImpactLaw& law, const Eigen::MatrixXd& G,
                                               const Eigen::VectorXd& gamma_minus,
                                               const laws::ContactSet& closed,
                                               const laws::ImpactOutcome& outcome,
                                               double degeneracy_tolerance, double velocity_scale,
                                               const std::vector<int>& held = {});

/// \brief Impact saltation, Newton or Poisson, on a closed set J with guard g_i, (T1) with
/// h = g_i = W_i^T q + g_r,i + r_i(t), h_x = (W_i^T, 0), hdot = gamma_i- = W_i^T u- + r_i'(t),
/// R(q, u, t) = (q, u + M^-1 W_J Lambda_J(W_J^T u + r_J'(t))), so
///     R_x = [I 0; 0 I + M^-1 W_J D W_J^T],  R_t = (0, M^-1 W_J D r_J''(t)),
/// F- = F_before(x-, t), F+ = F_after(x+, t) (the modes' vector fields, ModeFlow generators).
/// `before` / `after` are the modes (stuck sets) before and after the event; when `after`
/// holds contacts the impact left at gamma+ = 0 this is the capture (captureSaltation).
[[nodiscard]] Eigen::MatrixXd impactSaltation(const LinearLagrangianSystem& system, double t,
                                              const Eigen::VectorXd& x_minus,
                                              const Eigen::VectorXd& x_plus,
                                              const ImpactJacobian& jacobian, int contact,
                                              const ModeFlow& before, const ModeFlow& after);

/// \brief Capture into persistent contact (a plastic impact, e_i = 0, or the engine's cut of an
/// accumulation, which makes e_i = 0): (T1) as impactSaltation with F+ the constrained field of
/// the mode `after` (contact i stuck). W_i^T dq+ = (gamma_i+/gamma_i-) W_i^T dq- = 0 and
/// W_i^T du+ = 0: S maps onto the tangent space of {g_i = 0, gamma_i = 0} and is singular
/// (rank <= 2f - 2 per captured contact, det S = 0). Throws laws::InputError if `after` does
/// not hold `contact`.
[[nodiscard]] Eigen::MatrixXd captureSaltation(const LinearLagrangianSystem& system, double t,
                                               const Eigen::VectorXd& x_minus,
                                               const Eigen::VectorXd& x_plus,
                                               const ImpactJacobian& jacobian, int contact,
                                               const ModeFlow& before, const ModeFlow& after);

/// \brief Opening of stuck contact i at lambda_i = 0: (T1) with R = identity, h = lambda_i =
/// (force row of i in `before`) z, hdot = lambda_i' = (force row) A_before z, so
///     S = I + (F+ - F-) h_x / lambda_i',
/// and F+ - F- = M^-1 W_i lambda_i-terms vanish at lambda_i = 0 (the constrained field of J
/// with lambda_i = 0 is the field of J \ {i}): S = I up to the round-off of lambda_i(t*).
/// Returns the formula's value (not I by fiat). `hdot_out`, if given, receives lambda_i'.
[[nodiscard]] Eigen::MatrixXd openingSaltation(const LinearLagrangianSystem& system, double t,
                                               const Eigen::VectorXd& x, int contact,
                                               const ModeFlow& before, const ModeFlow& after,
                                               double* hdot_out = nullptr);

/// The vector field (q', u') of a mode at (x, t): the first 2f rows of A z, z = augment(x, t).
[[nodiscard]] Eigen::VectorXd modeVectorField(const ModeFlow& mode, const Eigen::VectorXd& x,
                                              double t);

}  // namespace impactkit::core
