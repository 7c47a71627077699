#pragma once
/// \file
/// \brief A named parameter of a system, the one a continuation (`impactkit continue`) or a
/// parameter sweep (`impactkit bifurcation`) varies: get it from and set it on a
/// core::SystemDescription (a value type: setting returns a new description). docs/periodic.md,
/// "The continuation parameter".
///
/// The names (`parseSystemParameter`):
///  - `omega`: the forcing frequency, the one nonzero frequency shared by every time-dependent
///    term of f(t) and r(t) of eq. 2 / 4 (constant terms, omega_k = 0, are left alone). A system
///    whose terms have several different nonzero frequencies is refused: scaling them together
///    or moving one of them are both plausible and neither is clearly meant. Setting omega
///    changes the frequencies only, never the amplitudes (the beam's frame excitation gives a
///    forcing proportional to omega^2: `omega` on the beam's description is not the beam
///    example rebuilt at another omega). Range: > 0.
///  - `amplitude`: the scale of the forcing, A = the largest |a_k,i| over the time-dependent
///    terms of f(t) (of r(t) if f has none); setting A' multiplies every time-dependent term of
///    f(t) AND r(t) by A' / A (a frame excitation moves both). Range: > 0 (A = 0 would leave no
///    forcing period).
///  - `restitution`: every contact's restitution coefficient at once (reading it needs them all
///    equal); `restitution[i]`: contact i's. Range: [0, 1] (eq. 11 / 14).
///  - `gap[i]`: the constant gap offset g_r,i of contact i (eq. 4). Range: any finite number.
///  - `damping`: the scale of C, D = max |C_ij|; setting D' multiplies C by D' / D. Range: > 0
///    (C > 0 is Theorem 1's assumption and validation's; a system with C = 0 has no scale).
/// Indices are 0-based. Every error is a laws::InputError at "continuation.parameter".

#include <string>

#include "impactkit/core/model/linear_lagrangian_system.hpp"
#include "impactkit/core/model/system_description.hpp"

namespace impactkit::analysis {

enum class ParameterKind { Omega, Amplitude, Restitution, Gap, Damping };

struct SystemParameter {
  ParameterKind kind = ParameterKind::Omega;
  /// The contact of `restitution[i]` / `gap[i]`; -1 for `restitution` (every contact) and for
  /// the parameters without an index.
  int index = -1;

  /// The canonical name: "omega", "amplitude", "restitution", "restitution[2]", "gap[0]",
  /// "damping" (parseSystemParameter(p.name()) == p).
  [[nodiscard]] std::string name() const;
  /// The physical unit ("rad/s", "N", "", "m", "Ns/m") for labels.
  [[nodiscard]] std::string unit() const;
  friend bool operator==(const SystemParameter&, const SystemParameter&) = default;
};

/// The names accepted, for messages and help texts.
[[nodiscard]] std::string systemParameterNames();

/// Parses "omega", "amplitude", "restitution", "restitution[i]", "gap[i]", "damping" (spaces
/// around the brackets allowed, i a non-negative integer). Throws laws::InputError at
/// "continuation.parameter" otherwise. The index is checked against a system by
/// checkSystemParameter / systemParameterValue / withSystemParameter.
[[nodiscard]] SystemParameter parseSystemParameter(const std::string& text);

/// Throws laws::InputError at "continuation.parameter" unless the parameter exists on this
/// system (index < contacts; a forcing with one nonzero frequency for omega; a time-dependent
/// forcing for amplitude; equal coefficients for `restitution`; C != 0 for damping).
void checkSystemParameter(const SystemParameter& parameter, const core::SystemDescription& system);

/// The parameter's value on the system (checkSystemParameter first).
[[nodiscard]] double systemParameterValue(const SystemParameter& parameter,
                                          const core::SystemDescription& system);

/// Throws laws::InputError at "continuation.parameter" unless `value` is finite and in the
/// parameter's physical range (see the file comment).
void checkSystemParameterValue(const SystemParameter& parameter, double value);

/// A copy of `system` with the parameter set to `value` (checkSystemParameter and
/// checkSystemParameterValue first). The copy is not validated; its initial states are kept.
[[nodiscard]] core::SystemDescription withSystemParameter(const SystemParameter& parameter,
                                                          const core::SystemDescription& system,
                                                          double value);

/// The validated system with the parameter set to `value`. With `drop_initial_states` the
/// master's and slave's initial states are removed first (a continuation needs neither, and a
/// moved gap may make them infeasible: validation would refuse the system for them).
[[nodiscard]] core::LinearLagrangianSystem systemAtParameter(const SystemParameter& parameter,
                                                             const core::SystemDescription& system,
                                                             double value,
                                                             bool drop_initial_states = true);

}  // namespace impactkit::analysis
