#include "impactkit/core/examples/examples.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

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

SystemDescription impactOscillatorExample(const ImpactOscillatorParameters& p) {
  SystemDescription s;
  s.name = "impact-oscillator";
  s.M = Eigen::MatrixXd::Constant(1, 1, p.m);
  s.C = Eigen::MatrixXd::Constant(1, 1, p.c);
  s.K = Eigen::MatrixXd::Constant(1, 1, p.k);
  s.W = Eigen::MatrixXd::Constant(1, 1, -1.0);  // g = g_r - q
  s.g_r = Eigen::VectorXd::Constant(1, p.g_r);
  s.forcing = HarmonicSignal(1, {Harmonic{Eigen::VectorXd::Constant(1, p.F), p.omega, 0.0}});
  s.gap_offset = HarmonicSignal(1);
  s.impact_law = {laws::ImpactLawKind::Newton, Eigen::VectorXd::Constant(1, p.restitution)};
  s.allow_undamped = p.c == 0.0;
  s.master = InitialState{Eigen::VectorXd::Zero(1), Eigen::VectorXd::Zero(1)};
  s.slave = InitialState{Eigen::VectorXd::Constant(1, -0.2), Eigen::VectorXd::Constant(1, 0.3)};
  return s;
}

SystemDescription beamExample(const BeamParameters& p) {
  if (p.node != 1 && p.node != 2) {
    throw std::invalid_argument("beam: node must be 1 or 2 (the interior nodes of mode 3)");
  }
  if (p.modes < kMinBeamModes || p.modes > kMaxBeamModes) {
    throw std::invalid_argument("beam: modes must be in " + std::to_string(kMinBeamModes) + ".." +
                                std::to_string(kMaxBeamModes) + ", got " + std::to_string(p.modes));
  }
  if (p.contacts < 1 || p.contacts > kMaxBeamContacts) {
    throw std::invalid_argument("beam: contacts must be in 1.." + std::to_string(kMaxBeamContacts) +
                                ", got " + std::to_string(p.contacts));
  }
  const int f = p.modes;
  const int m = p.contacts;
  std::vector<double> xi_c;
  if (m == 1) {
    const std::vector<double> nodes = cantileverNodes(3);
    if (nodes.size() != 2)
      throw std::runtime_error("beam: mode 3 does not have two interior nodes");
    xi_c.push_back(nodes[static_cast<std::size_t>(p.node - 1)]);
  } else {
    for (int j = 0; j < m; ++j) xi_c.push_back(0.5 + 0.45 * j / (m - 1));
  }

  SystemDescription s;
  s.name = "beam";
  // eq. 52: with int_0^l v_i v_j dx = l delta_ij, M = rho A l I and C = d l I; K from
  // int v_i'' EI v_j'' dx = EI / l^3 (beta_i l)^4 delta_ij.
  s.M = p.rhoAl * Eigen::MatrixXd::Identity(f, f);
  s.C = p.dl * Eigen::MatrixXd::Identity(f, f);
  s.K = Eigen::MatrixXd::Zero(f, f);
  s.W.resize(f, m);
  Eigen::VectorXd force_amplitude(f);
  for (int i = 0; i < f; ++i) {
    const CantileverMode mode(i + 1);
    s.K(i, i) = p.EI_over_l3 * std::pow(mode.b, 4);
    // With eq. 49 as printed v_1(x_c) < 0; g = -(v(x_c)^T q + e) keeps the paper's master state
    // admissible, so W = -v(x_c).
    for (int j = 0; j < m; ++j) s.W(i, j) = -mode.value(xi_c[static_cast<std::size_t>(j)]);
    // eq. 52: f = -int v rho A dx * e''(t) = rho A l (int_0^1 v dxi) e0 omega^2 cos(omega t),
    // i.e. f_i = -2 rho A l sigma_i / (beta_i l) e0 omega^2 cos(omega t).
    force_amplitude(i) = p.rhoAl * mode.integral() * p.e0 * p.omega * p.omega;
  }
  s.g_r = Eigen::VectorXd::Zero(m);
  s.forcing = HarmonicSignal(f, {Harmonic{force_amplitude, p.omega, 0.0}});
  if (p.frame_in_gap) {
    // g = -(v^T q + e(t)) = W^T q + r(t) with r(t) = -e0 cos(omega t).
    s.gap_offset = HarmonicSignal(m, {Harmonic{Eigen::VectorXd::Constant(m, -p.e0), p.omega, 0.0}});
  } else {
    s.gap_offset = HarmonicSignal(m);
  }
  s.impact_law = {laws::ImpactLawKind::Poisson, Eigen::VectorXd::Constant(m, p.restitution)};
  // The paper's initial states (f = 3), truncated or padded with zeros.
  const Eigen::Vector3d q_m(0.05, 0.0, 0.0);
  const Eigen::Vector3d q_s = -Eigen::Vector3d(0.14, 0.023, 0.0081);
  const int head = std::min(f, 3);
  s.master = InitialState{Eigen::VectorXd::Zero(f), Eigen::VectorXd::Zero(f)};
  s.slave = InitialState{Eigen::VectorXd::Zero(f), Eigen::VectorXd::Zero(f)};
  s.master->q0.head(head) = q_m.head(head);
  s.slave->q0.head(head) = q_s.head(head);
  return s;
}

std::vector<std::string> exampleNames() {
  return {"double-mass", "beam", "impact-oscillator"};
}

SystemDescription exampleByName(const std::string& name) {
  if (name == "double-mass") return doubleMassExample();
  if (name == "beam") return beamExample();
  if (name == "impact-oscillator") return impactOscillatorExample();
  throw laws::InputError(
      "example", "unknown example '" + name + "' (known: double-mass, beam, impact-oscillator)");
}

SystemDescription exampleByName(const std::string& name, const ExampleVariant& variant) {
  if (!variant.empty() && name != "beam") {
    // The first option given, by its path.
    const char* first = variant.node != 0            ? "example.node"
                        : !variant.beam_stop.empty() ? "example.beam_stop"
                        : variant.modes              ? "example.modes"
                                                     : "example.contacts";
    throw laws::InputError(first, "only with the example beam");
  }
  if (name != "beam") return exampleByName(name);
  BeamParameters p;
  if (variant.node != 0) {
    if (variant.node != 1 && variant.node != 2)
      throw laws::InputError("example.node", std::to_string(variant.node) + " (expected 1 or 2)");
    p.node = variant.node;
  }
  if (!variant.beam_stop.empty()) {
    if (variant.beam_stop != "fixed" && variant.beam_stop != "moving")
      throw laws::InputError("example.beam_stop",
                             "'" + variant.beam_stop + "' (expected fixed or moving)");
    p.frame_in_gap = variant.beam_stop == "fixed";
  }
  if (variant.modes) {
    if (*variant.modes < kMinBeamModes || *variant.modes > kMaxBeamModes)
      throw laws::InputError("example.modes", std::to_string(*variant.modes) + " (expected " +
                                                  std::to_string(kMinBeamModes) + ".." +
                                                  std::to_string(kMaxBeamModes) + ")");
    p.modes = *variant.modes;
  }
  if (variant.contacts) {
    if (*variant.contacts < 1 || *variant.contacts > kMaxBeamContacts)
      throw laws::InputError("example.contacts", std::to_string(*variant.contacts) +
                                                     " (expected 1.." +
                                                     std::to_string(kMaxBeamContacts) + ")");
    if (variant.node != 0 && *variant.contacts != 1)
      throw laws::InputError("example.node", "only with one support (contacts 1)");
    p.contacts = *variant.contacts;
  }
  return beamExample(p);
}

}  // namespace impactkit::core
