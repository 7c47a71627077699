#pragma once
/// \file
/// \brief Persistent contact: the acceleration-level complementarity 0 <= lambda ⊥ gamma_dot >= 0
/// on a set of closed contacts (an LCP in G_JJ), the bilateral contact forces of a fixed stuck
/// set during a smooth phase, and the M-orthogonal projections that keep g and gamma of closed
/// contacts at round-off.
///
/// With the free acceleration a0 = M^-1 (f - C u - K q) the constraint accelerations are
/// gamma_dot = W^T (a0 + M^-1 W_J lambda_J) + r''(t) = G_JJ lambda_J + b_J with
/// b_J = W_J^T a0 + r''_J(t) (differentiate gamma = W^T u + r'(t), eq. 4, once more).

#include <Eigen/Cholesky>
#include <Eigen/Core>

#include "impactkit/core/model/linear_lagrangian_system.hpp"
#include "impactkit/laws/contact_set.hpp"
#include "impactkit/laws/lcp.hpp"

namespace impactkit::core {

/// Result of the acceleration-level LCP on a candidate set.
struct ContactForceDecision {
  laws::ContactSet stuck;     ///< contacts with lambda_i > 0: they stay closed
  Eigen::VectorXd lambda;     ///< m entries, zero off the candidate set
  Eigen::VectorXd gamma_dot;  ///< m entries of the constraint accelerations with these forces
};

/// Solves 0 <= lambda_J ⊥ G_JJ lambda_J + b_J >= 0 for the candidate set J (contacts with
/// g = 0 and gamma = 0), given the free acceleration a0 at time t. A contact stays closed when
/// lambda_i > force_tolerance * lambda_scale with lambda_scale = |b_J|_inf / max_i G_ii: a
/// degenerate contact (lambda_i = gamma_dot_i = 0) is released.
[[nodiscard]] ContactForceDecision decideClosedContacts(const LinearLagrangianSystem& system,
                                                        const laws::ContactSet& candidates,
                                                        const Eigen::Ref<const Eigen::VectorXd>& a0,
                                                        double t, double force_tolerance,
                                                        const laws::LcpOptions& lcp = {});

/// Moves q M-orthogonally onto {W_J^T q + g_r,J + r_J(t) = 0}:
/// q <- q - M^-1 W_J G_JJ^-1 g_J(q, t). Returns the correction dq.
Eigen::VectorXd projectPositions(const LinearLagrangianSystem& system, const laws::ContactSet& J,
                                 double t, Eigen::Ref<Eigen::VectorXd> q);
/// Moves u M-orthogonally onto {W_J^T u + r'_J(t) = 0}: u <- u - M^-1 W_J G_JJ^-1 gamma_J.
/// Returns the correction du.
Eigen::VectorXd projectVelocities(const LinearLagrangianSystem& system, const laws::ContactSet& J,
                                  double t, Eigen::Ref<Eigen::VectorXd> u);

/// The bilateral forces of a fixed stuck set S during a smooth phase: lambda_S solves
/// G_SS lambda_S = -b_S, so that gamma_dot_S = 0 and the stuck contacts stay closed.
/// reset() factorizes G_SS once per phase; apply() allocates nothing.
class StuckContactForces {
 public:
  StuckContactForces() = default;
  void reset(const LinearLagrangianSystem& system, const laws::ContactSet& stuck);

  [[nodiscard]] const laws::ContactSet& stuck() const { return stuck_; }
  [[nodiscard]] bool empty() const { return stuck_.empty(); }
  /// Adds the contact forces to the free acceleration a (in place) and writes the m contact
  /// forces into lambda (zero off S).
  void apply(double t, Eigen::Ref<Eigen::VectorXd> a, Eigen::Ref<Eigen::VectorXd> lambda);

 private:
  const LinearLagrangianSystem* system_ = nullptr;
  laws::ContactSet stuck_;
  Eigen::LLT<Eigen::MatrixXd> G_SS_;
  Eigen::MatrixXd W_S_;      // f x s
  Eigen::MatrixXd MinvW_S_;  // f x s
  Eigen::VectorXd b_, r2_;
};

}  // namespace impactkit::core
