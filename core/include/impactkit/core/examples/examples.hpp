#pragma once
/// \file
/// \brief The paper's two examples (Section 7), built from their physical parameters.

#include <optional>
#include <string>
#include <vector>

#include "impactkit/core/model/system_description.hpp"

namespace impactkit::core {

/// Example 1 (eq. 46, Figure 2): two masses on spring-dampers, the upper one forced, each with a
/// stop; generalized Poisson law, the paper's parameters and initial conditions.
struct DoubleMassParameters {
  double m1 = 2.0, m2 = 2.0;        // kg
  double k1 = 1.0, k2 = 1.0;        // N/m
  double c1 = 0.02, c2 = 0.02;      // Ns/m
  double g_r1 = -1.6, g_r2 = -1.5;  // m
  double f0 = 5.0;                  // N, on mass 2
  double omega = 3.0;               // rad/s
  double restitution = 0.8;         // both contacts
};
[[nodiscard]] SystemDescription doubleMassExample(const DoubleMassParameters& p = {});

/// Example 2 (eqs. 48-53, Figure 4): a clamped-free beam with one support at a node x_c of
/// mode 3, the frame excited by e(t) = e0 cos(omega t), Galerkin with the first three modes.
/// `modes` and `contacts` extend it (docs/system-file.md, "The built-in examples"): Galerkin with
/// the first N modes, and m supports; the defaults (3, 1) give the paper's model bit for bit.
struct BeamParameters {
  double rhoAl = 1.0;       // kg
  double EI_over_l3 = 1.0;  // N/m
  double dl = 0.085;        // Ns/m
  double e0 = 0.03;         // m
  double omega = 9.5;       // rad/s
  double restitution = 0.7;
  /// Which interior node of mode 3 carries the support: 1 (x_c/l ~ 0.50) or 2 (~ 0.87, default,
  /// the one nearer the free end).
  int node = 2;
  /// true: the stop is fixed in space while the frame moves, so the gap w(t, x_c) = v^T q + e(t)
  /// has the rheonomic offset r(t) = -e0 cos(omega t) (the paper's w measured from the frame);
  /// false: the stop moves with the frame, r = 0.
  bool frame_in_gap = true;
  /// Galerkin modes N, kMinBeamModes..kMaxBeamModes (3: the paper's). The initial states are the
  /// paper's, truncated (N < 3) or padded with zeros (N > 3).
  int modes = 3;
  /// Supports m, 1..kMaxBeamContacts. m = 1: the paper's support at the node `node` of mode 3;
  /// m >= 2: supports at x_j / l = 0.5 + 0.45 (j - 1) / (m - 1), j = 1..m, evenly from mid-span
  /// to 0.95 (where |v_1| >= 0.68, so the paper's master state is admissible), `node` unused.
  int contacts = 1;
};
inline constexpr int kMinBeamModes = 1;
inline constexpr int kMaxBeamModes = 500;
inline constexpr int kMaxBeamContacts = 64;
[[nodiscard]] SystemDescription beamExample(const BeamParameters& p = {});

/// The single-DOF forced impact oscillator, the field's canonical system (docs/tangent.md):
///     m q'' + c q' + k q = F cos(omega t),   g = g_r - q >= 0  (one rigid stop at q = g_r),
/// W = -1, generalized Newton law (for one contact Newton and Poisson coincide) with
/// restitution e. The defaults have a stable period-1 orbit with one impact per forcing period
/// T = 2 pi / omega (its Floquet multipliers are checked against a closed form in
/// tests/core/test_tangent_oscillator.cpp); the initial state lies in its basin.
struct ImpactOscillatorParameters {
  double m = 1.0;            // kg
  double k = 1.0;            // N/m
  double c = 0.1;            // Ns/m
  double F = 1.0;            // N
  double omega = 2.5;        // rad/s
  double g_r = 0.05;         // m, the stop's distance from the spring's rest position
  double restitution = 0.8;  // Newton
};
[[nodiscard]] SystemDescription impactOscillatorExample(const ImpactOscillatorParameters& p = {});

/// The built-in example names ("double-mass", "beam", "impact-oscillator").
[[nodiscard]] std::vector<std::string> exampleNames();
/// The example with default parameters; throws std::invalid_argument naming the unknown name.
[[nodiscard]] SystemDescription exampleByName(const std::string& name);

/// The variant options of a built-in example (the CLI's --node, --beam-stop, --modes, --contacts;
/// Python's System.example keywords): beam only; unset members keep the example's defaults.
struct ExampleVariant {
  int node = 0;                 ///< 1 | 2 (BeamParameters::node); 0: the default
  std::string beam_stop;        ///< "fixed" | "moving" (BeamParameters::frame_in_gap); "": default
  std::optional<int> modes;     ///< BeamParameters::modes, kMinBeamModes..kMaxBeamModes
  std::optional<int> contacts;  ///< BeamParameters::contacts, 1..kMaxBeamContacts
  [[nodiscard]] bool empty() const { return node == 0 && beam_stop.empty() && !modes && !contacts; }
};

/// The example `name` with `variant` applied. Throws laws::InputError: "example" for an unknown
/// name, "example.node", "example.beam_stop", "example.modes", "example.contacts" for a variant
/// option out of range or given for an example other than the beam (the first one given).
[[nodiscard]] SystemDescription exampleByName(const std::string& name,
                                              const ExampleVariant& variant);

}  // namespace impactkit::core
