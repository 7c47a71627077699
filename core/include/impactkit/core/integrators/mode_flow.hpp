#pragma once
/// \file
/// \brief ModeFlow: the exact flow of one mode of the piecewise-LTI dynamics between events.
///
/// A mode is the system with a fixed set J of stuck contacts: persistent contact of the master
/// (g_J = 0, gamma_J = 0) or stuck clutches of the slave (gamma_J = 0). There the constraint force
/// is linear in the state (from W_J^T u' + r_J'' = 0):
///     lambda_J = G_JJ^-1 (W_J^T M^-1 (K q + C u - f(t)) - r_J''(t)),
/// so u' = P M^-1 (f - K q - C u) - M^-1 W_J G_JJ^-1 r_J'', with P = I - M^-1 W_J G_JJ^-1 W_J^T
/// (J empty: P = I, the free flight of eq. 2). With harmonic f and r the mode is an autonomous
/// linear system in the augmented state
///     z = (q, u, 1, c_1, s_1, ..., c_K, s_K),   c_k = cos(omega_k t + phi_k), s_k = sin(...)
/// (one (c_k, s_k) pair per harmonic term of f and of r), z' = A z, so z(t0 + dt) = e^{A dt} z(t0)
/// exactly. Resonance and omega = 0 need no special case, and the gap, the constraint velocity and
/// lambda are linear functionals of z. The matrix exponential is Eigen's (scaling and squaring
/// with Pade approximants, unsupported/Eigen/MatrixFunctions), on all of A below kBlockMinSize
/// states and on each closed block of A from there on (docs/simulation.md, "Large generators").

#include <Eigen/Core>
#include <memory>

#include "impactkit/core/model/linear_lagrangian_system.hpp"
#include "impactkit/laws/contact_set.hpp"

namespace impactkit::core {

namespace detail {
struct BlockStructure;
}

class ModeFlow {
 public:
  /// The mode of `system` with stuck set `stuck` (may be empty). Factorizes G_JJ once.
  ModeFlow(const LinearLagrangianSystem& system, laws::ContactSet stuck);

  [[nodiscard]] const laws::ContactSet& stuck() const { return stuck_; }
  /// Size of the augmented state z.
  [[nodiscard]] int augmentedSize() const { return static_cast<int>(A_.rows()); }
  /// The generator A of z' = A z.
  [[nodiscard]] const Eigen::MatrixXd& generator() const { return A_; }
  /// e^{A dt}. From kBlockMinSize states on, one Pade per closed block of A (the same matrix to
  /// round-off, exact zeros where the states do not couple; integrators/block_structure.hpp).
  [[nodiscard]] Eigen::MatrixXd transition(double dt) const;
  static constexpr int kBlockMinSize = 48;

  /// z at time t for the mechanical state (q, u): the harmonic states are set from t exactly.
  [[nodiscard]] Eigen::VectorXd augment(const Eigen::Ref<const Eigen::VectorXd>& q,
                                        const Eigen::Ref<const Eigen::VectorXd>& u, double t) const;
  /// Exact state after dt from (q, u) at t: writes q, u at t + dt.
  void propagate(double t, double dt, Eigen::VectorXd& q, Eigen::VectorXd& u) const;

  /// Linear functionals of z (rows): g = Gap z, gamma = Velocity z, lambda_J = Force z (J rows).
  [[nodiscard]] const Eigen::MatrixXd& gapRows() const { return gap_rows_; }
  [[nodiscard]] const Eigen::MatrixXd& velocityRows() const { return velocity_rows_; }
  [[nodiscard]] const Eigen::MatrixXd& forceRows() const { return force_rows_; }

  /// The largest |imaginary part| of A's eigenvalues: the mode's highest angular frequency (an
  /// event-location step bound uses it).
  [[nodiscard]] double maxFrequency() const { return max_frequency_; }

 private:
  laws::ContactSet stuck_;
  int f_ = 0, m_ = 0;
  struct Term {
    double omega, phase;
  };
  std::vector<Term> terms_;  // f terms first, then r terms
  Eigen::MatrixXd A_;
  Eigen::MatrixXd gap_rows_, velocity_rows_, force_rows_;
  double max_frequency_ = 0.0;
  std::shared_ptr<const detail::BlockStructure> blocks_;  // set from kBlockMinSize states on
};

}  // namespace impactkit::core
