#pragma once
/// \file
/// \brief Shared by the tangent tests: the plain master run as a flow map x0 -> x(t1) and its
/// central finite-difference Jacobian (the independent reference of the fundamental matrix), and
/// the master's initial state as one vector.

#include <Eigen/Core>
#include <algorithm>
#include <cmath>

#include "impactkit/core/engine/master_simulation.hpp"
#include "impactkit/core/tangent/tangent_propagator.hpp"

namespace impactkit::test {

/// The claim of issue 18: the fundamental matrix to ~1e-6 relative against central differences.
inline constexpr double kFdTolerance = 1e-6;
/// Central-difference step (relative): truncation ~ h^2 |x'''| and round-off ~ 1e-16 / h both
/// far below kFdTolerance for the horizons of the tangent tests.
inline constexpr double kFdStep = 1e-6;

/// The tangent tests' options: impacts must be at least 1e-3 of the velocity scale away from
/// grazing (a perturbation of kFdStep cannot change the event sequence), so a clear flag also
/// says that; no two impacts of coupled contacts within 1 ms.
inline core::TangentOptions testOptions() {
  core::TangentOptions o;
  o.grazing_tolerance = 1e-3;
  o.simultaneity_tolerance = 1e-3;
  return o;
}

/// The master's initial state x0 = (q0, u0) of a description (2f entries).
inline Eigen::VectorXd initialState(const core::SystemDescription& d) {
  Eigen::VectorXd x(2 * d.dofs());
  x << d.master->q0, d.master->u0;
  return x;
}

/// The master engine's flow map (simulateMaster, the exact integrator of `options`, no output
/// grid before t1): x0 = (q0, u0) at t = 0 -> (q, u) at t1.
inline Eigen::VectorXd flowMap(const core::LinearLagrangianSystem& sys, const Eigen::VectorXd& x0,
                               double t1, const core::TangentOptions& options) {
  const int f = sys.dofs();
  core::SimulationOptions o = options.simulation;
  o.dt_output = t1;
  const core::SimulationResult r =
      core::simulateMaster(sys, core::InitialState{x0.head(f), x0.tail(f)}, t1, o);
  Eigen::VectorXd x(2 * f);
  x << r.final_state.q_m, r.final_state.u_m;
  return x;
}

/// Central differences of flowMap, step h_j = h max(1, |x0_j|) per column: truncation
/// O(h^2) and round-off O(1e-16 / h) relative.
inline Eigen::MatrixXd finiteDifferenceJacobian(const core::LinearLagrangianSystem& sys,
                                                const Eigen::VectorXd& x0, double t1,
                                                const core::TangentOptions& options, double h) {
  const auto n = x0.size();
  Eigen::MatrixXd J(n, n);
  for (Eigen::Index j = 0; j < n; ++j) {
    const double hj = h * std::max(1.0, std::abs(x0(j)));
    Eigen::VectorXd xp = x0, xm = x0;
    xp(j) += hj;
    xm(j) -= hj;
    J.col(j) = (flowMap(sys, xp, t1, options) - flowMap(sys, xm, t1, options)) / (2.0 * hj);
  }
  return J;
}

/// max |A - B| / max(1, max |B|).
inline double relativeError(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B) {
  return (A - B).cwiseAbs().maxCoeff() / std::max(1.0, B.cwiseAbs().maxCoeff());
}

}  // namespace impactkit::test
