#pragma once
/// \file
/// \brief Systems shared by several core test modules (header-only: each test_*.cpp is its own
/// executable, so the fixtures are inline functions, not a library).

#include <Eigen/Core>

#include "impactkit/core/model/harmonic_signal.hpp"
#include "impactkit/core/model/system_description.hpp"
#include "impactkit/laws/impact_law.hpp"

namespace impactkit::test {

/// A 3-DOF chain with two coupled contacts: G = W^T M^-1 W is not diagonal (G_01 != 0). Equal
/// Poisson coefficients (0.7, 0.7), so the impact law is maximal monotone (A3); the master and
/// slave start apart so that the observer has an error to remove.
inline core::SystemDescription coupledThreeDof() {
  core::SystemDescription s;
  s.name = "three-dof";
  s.M = Eigen::Vector3d(1.0, 1.5, 1.0).asDiagonal();
  s.K.resize(3, 3);
  s.K << 2, -1, 0, -1, 2, -1, 0, -1, 1;
  s.C = 0.03 * s.K + 0.02 * Eigen::MatrixXd::Identity(3, 3);
  s.W.resize(3, 2);
  s.W << 1.0, 0.0, 0.6, 1.0, 0.0, 0.4;
  s.g_r = Eigen::Vector2d(0.3, 0.3);
  s.forcing = core::HarmonicSignal(3, {core::Harmonic{Eigen::Vector3d(0.0, 0.0, 1.2), 1.1, 0.0}});
  s.gap_offset = core::HarmonicSignal(2);
  s.impact_law = {laws::ImpactLawKind::Poisson, Eigen::Vector2d(0.7, 0.7)};
  s.master = core::InitialState{Eigen::Vector3d(0.1, 0.0, -0.2), Eigen::Vector3d(-0.5, 0.0, 0.3)};
  s.slave = core::InitialState{Eigen::Vector3d(0.4, -0.3, 0.5), Eigen::Vector3d(0.2, 0.6, -0.4)};
  return s;
}

}  // namespace impactkit::test
