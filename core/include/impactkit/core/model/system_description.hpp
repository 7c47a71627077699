#pragma once
/// \file
/// \brief SystemDescription: the plain data of a linear Lagrangian system with unilateral
/// constraints (eqs. 2-4, 24-28), as a file or a built-in example states it, before validation.

#include <Eigen/Core>
#include <optional>
#include <string>

#include "impactkit/core/model/harmonic_signal.hpp"
#include "impactkit/laws/impact_law.hpp"

namespace impactkit::core {

/// Initial state (q0, u0) of a run.
struct InitialState {
  Eigen::VectorXd q0;
  Eigen::VectorXd u0;
};

/// M u' + C u + K q = W lambda + f(t) (eq. 2), g = W^T q + g_r + r(t), gamma = W^T u + r'(t)
/// (eq. 4 with the rheonomic offset r(t); r = 0 gives the paper's autonomous constraints).
struct SystemDescription {
  std::string name;
  Eigen::MatrixXd M;  ///< mass, f x f, symmetric positive definite
  Eigen::MatrixXd C;  ///< damping, f x f, symmetric part positive definite (Theorem 1 needs C > 0)
  Eigen::MatrixXd K;  ///< stiffness, f x f, symmetric positive definite
  Eigen::MatrixXd W;  ///< generalized force directions, f x m, full column rank
  Eigen::VectorXd g_r;        ///< constant gap offset, m
  HarmonicSignal forcing;     ///< f(t), dimension f
  HarmonicSignal gap_offset;  ///< r(t), dimension m
  laws::ImpactLaw impact_law;
  std::optional<InitialState> master;  ///< the observed system's initial state
  std::optional<InitialState> slave;   ///< the observer's initial state
  /// Permit a merely positive semi-definite C (C = 0 included). Theorem 1 then does not apply.
  bool allow_undamped = false;

  [[nodiscard]] int dofs() const { return static_cast<int>(M.rows()); }
  [[nodiscard]] int contacts() const { return static_cast<int>(W.cols()); }
};

}  // namespace impactkit::core
