#include "impactkit/core/examples/examples.hpp"

#include <cmath>
#include <stdexcept>

#include "impactkit/core/examples/cantilever_modes.hpp"
#include "impactkit/laws/errors.hpp"

namespace impactkit::core {

SystemDescription doubleMassExample(const DoubleMassParameters& p) {
  SystemDescription s;
  s.name = "double-mass";
  s.M = Eigen::Vector2d(p.m1, p.m2).asDiagonal();
  s.C.resize(2, 2);
  s.C << p.c1 + p.c2, -p.c2, -p.c2, p.c2;
  s.K.resize(2, 2);
  s.K << p.k1 + p.k2, -p.k2, -p.k2, p.k2;
  s.W = Eigen::MatrixXd::Identity(2, 2);
  s.g_r = Eigen::Vector2d(p.g_r1, p.g_r2);
  s.forcing = HarmonicSignal(2, {Harmonic{Eigen::Vector2d(0.0, p.f0), p.omega, 0.0}});
  s.gap_offset = HarmonicSignal(2);
  s.impact_law = {laws::ImpactLawKind::Poisson, Eigen::Vector2d::Constant(p.restitution)};
  s.master = InitialState{Eigen::Vector2d(1.6, 1.8), Eigen::Vector2d(1.0, 1.0)};
  s.slave = InitialState{Eigen::Vector2d(1.6, 1.6), Eigen::Vector2d(2.0, 1.3)};
  return s;
}

SystemDescription beamExample(const BeamParameters& p) {
  if (p.node != 1 && p.node != 2) {
    throw std::invalid_argument("beam: node must be 1 or 2 (the interior nodes of mode 3)");
  }
  constexpr int kModes = 3;
  const std::vector<double> nodes = cantileverNodes(3);
  if (nodes.size() != 2) throw std::runtime_error("beam: mode 3 does not have two interior nodes");
  const double xi_c = nodes[static_cast<std::size_t>(p.node - 1)];

  SystemDescription s;
  s.name = "beam";
  // eq. 52: with int_0^l v_i v_j dx = l delta_ij, M = rho A l I and C = d l I; K from
  // int v_i'' EI v_j'' dx = EI / l^3 (beta_i l)^4 delta_ij.
  s.M = p.rhoAl * Eigen::MatrixXd::Identity(kModes, kModes);
  s.C = p.dl * Eigen::MatrixXd::Identity(kModes, kModes);
  s.K = Eigen::MatrixXd::Zero(kModes, kModes);
  s.W.resize(kModes, 1);
  Eigen::VectorXd force_amplitude(kModes);
  for (int i = 0; i < kModes; ++i) {
    const CantileverMode mode(i + 1);
    s.K(i, i) = p.EI_over_l3 * std::pow(mode.b, 4);
    // With eq. 49 as printed v_1(x_c) < 0; g = -(v(x_c)^T q + e) keeps the paper's master state
    // admissible, so W = -v(x_c).
    s.W(i, 0) = -mode.value(xi_c);
    // eq. 52: f = -int v rho A dx * e''(t) = rho A l (int_0^1 v dxi) e0 omega^2 cos(omega t),
    // i.e. f_i = -2 rho A l sigma_i / (beta_i l) e0 omega^2 cos(omega t).
    force_amplitude(i) = p.rhoAl * mode.integral() * p.e0 * p.omega * p.omega;
  }
  s.g_r = Eigen::VectorXd::Zero(1);
  s.forcing = HarmonicSignal(kModes, {Harmonic{force_amplitude, p.omega, 0.0}});
  if (p.frame_in_gap) {
    // g = -(v^T q + e(t)) = W^T q + r(t) with r(t) = -e0 cos(omega t).
    s.gap_offset = HarmonicSignal(1, {Harmonic{Eigen::VectorXd::Constant(1, -p.e0), p.omega, 0.0}});
  } else {
    s.gap_offset = HarmonicSignal(1);
  }
  s.impact_law = {laws::ImpactLawKind::Poisson, Eigen::VectorXd::Constant(1, p.restitution)};
  s.master = InitialState{Eigen::Vector3d(0.05, 0.0, 0.0), Eigen::Vector3d::Zero()};
  s.slave = InitialState{-Eigen::Vector3d(0.14, 0.023, 0.0081), Eigen::Vector3d::Zero()};
  return s;
}

std::vector<std::string> exampleNames() {
  return {"double-mass", "beam"};
}

SystemDescription exampleByName(const std::string& name) {
  if (name == "double-mass") return doubleMassExample();
  if (name == "beam") return beamExample();
  throw laws::InputError("example", "unknown example '" + name + "' (known: double-mass, beam)");
}

}  // namespace impactkit::core
