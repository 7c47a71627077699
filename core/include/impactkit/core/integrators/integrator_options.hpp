#pragma once
/// \file
/// \brief Options of the event-driven simulation: the CVODE smooth-phase integrator and the
/// tolerances of event handling (contact detection, persistent contact, accumulation points).
/// Every default is documented here and in docs/simulation.md.

#include <array>
#include <string>
#include <vector>

#include "impactkit/laws/enum_names.hpp"
#include "impactkit/laws/lcp.hpp"

namespace impactkit::core {

/// CVODE's linear multistep family. Adams-Moulton (orders 1-12) suits the smooth, oscillatory,
/// non-stiff phases of the examples at tight tolerances; BDF (orders 1-5) is there for stiff
/// systems (large stiffness or damping ratios).
enum class IntegrationMethod { Adams, Bdf };

/// The names of IntegrationMethod (laws/enum_names.hpp).
constexpr auto enumNames(IntegrationMethod) {
  using N = laws::EnumName<IntegrationMethod>;
  return std::array{N{IntegrationMethod::Adams, "adams"}, N{IntegrationMethod::Bdf, "bdf"}};
}

[[nodiscard]] std::string toString(IntegrationMethod method);
/// "adams" | "bdf"; throws laws::InputError (with `field`, e.g. "integrator.method") otherwise.
[[nodiscard]] IntegrationMethod integrationMethodFromString(const std::string& name,
                                                            const std::string& field = {});

/// Which integrator runs the smooth phases between events. Cvode: SUNDIALS CVODE (variable
/// order, variable step, rtol/atol below). Exact: the closed-form flow of each mode
/// (ExactIntegrator: matrix exponential of the augmented linear system, roots bracketed on the
/// sampled root functions and bisected to round-off); rtol, atol, method and
/// max_internal_steps do not apply to it, max_step bounds its sampling step.
/// TimeStep: a fixed-step time-stepping scheme (TimeSteppingOptions below) in place of the
/// event-driven engine: impacts are applied at step midpoints on the predicted closed set, so
/// accumulation points are passed in finitely many steps; rtol, atol, method, max_step and the
/// root-finding tolerances do not apply to it.
enum class IntegratorKind { Cvode, Exact, TimeStep };

/// The names of IntegratorKind (laws/enum_names.hpp).
constexpr auto enumNames(IntegratorKind) {
  using N = laws::EnumName<IntegratorKind>;
  return std::array{N{IntegratorKind::Cvode, "cvode"}, N{IntegratorKind::Exact, "exact"},
                    N{IntegratorKind::TimeStep, "timestep"}};
}

[[nodiscard]] std::string toString(IntegratorKind kind);
/// "cvode" | "exact" | "timestep"; throws laws::InputError (with `field`) otherwise.
[[nodiscard]] IntegratorKind integratorKindFromString(const std::string& name,
                                                      const std::string& field = {});

/// The time-stepping schemes of IntegratorKind::TimeStep.
///  - VPreserving: trapezoidal half step, the continuous impact law at the midpoint on the
///    master's predicted closed set (the same set and law for the slave), trapezoidal half step.
///    V between master and slave is non-increasing at every step for any h whenever the impact
///    law is maximal monotone (docs/theory.md).
///  - MoreauJean: the field's standard theta-method step with the Newton law at velocity level
///    on the predicted active set (theta = 1/2), for comparison with other platforms.
enum class TimeSteppingScheme { VPreserving, MoreauJean };

/// The names of TimeSteppingScheme (laws/enum_names.hpp).
constexpr auto enumNames(TimeSteppingScheme) {
  using N = laws::EnumName<TimeSteppingScheme>;
  return std::array{N{TimeSteppingScheme::VPreserving, "v-preserving"},
                    N{TimeSteppingScheme::MoreauJean, "moreau-jean"}};
}

[[nodiscard]] std::string toString(TimeSteppingScheme scheme);
/// "v-preserving" | "moreau-jean"; throws laws::InputError (with `field`) otherwise.
[[nodiscard]] TimeSteppingScheme timeSteppingSchemeFromString(const std::string& name,
                                                              const std::string& field = {});

/// Options of IntegratorKind::TimeStep.
struct TimeSteppingOptions {
  TimeSteppingScheme scheme = TimeSteppingScheme::VPreserving;
  /// Fixed step h (simulated seconds).
  double step = 1e-4;
  /// Moreau-Jean's theta in [1/2, 1] (0.5 = trapezoidal smooth part, 1 = implicit Euler; below
  /// 1/2 the theta method is not A-stable); the V-preserving scheme ignores it.
  double theta = 0.5;
};

/// The smooth-phase integrator (SUNDIALS CVODE, dense direct linear solver, or the exact flow).
struct IntegratorOptions {
  IntegratorKind kind = IntegratorKind::Cvode;
  IntegrationMethod method = IntegrationMethod::Adams;
  /// CVODE relative tolerance on every state component; at least the unit round-off 2.2e-16
  /// (below it CVODE fails with CV_TOO_MUCH_ACC).
  double rtol = 1e-10;
  /// CVODE absolute tolerance on every state component (positions, velocities and, for the
  /// observer, the error state; in the system's units); > 0.
  double atol = 1e-12;
  /// Largest step. 0 = automatic: 1/8 of the shortest period among the undamped natural
  /// frequencies sqrt(eig(K, M)) and the forcing and gap-offset frequencies. A bounded step
  /// keeps a gap that dips below zero and comes back visible to the guard root (see
  /// SimulationOptions::gap_tolerance) and keeps the root search local.
  double max_step = 0.0;
  /// CVODE's cap on internal steps between two outputs (CVodeSetMaxNumSteps).
  long max_internal_steps = 100000;
  /// Only for kind == TimeStep.
  TimeSteppingOptions time_stepping;
};

/// Everything an event-driven run needs besides the system and the horizon.
struct SimulationOptions {
  IntegratorOptions integrator;
  /// Output grid spacing of the trajectory samples (simulated seconds). Samples at events are
  /// produced in addition. The grid never influences the integration (CVODE interpolates).
  double dt_output = 0.01;
  /// Further output instants (e.g. the report times of summary.json), merged with the grid and
  /// sampled as SampleKind::Grid; like the grid they do not influence the integration.
  std::vector<double> extra_output_times;
  /// A contact counts as closed (g_i = 0, Definition 2) at an event instant when
  /// g_i <= gap_tolerance (length units). Such contacts take part in the impact and in the
  /// contact-force problem; closed contacts are projected back to g_i = 0 exactly.
  double gap_tolerance = 1e-10;
  /// The root function of an open contact is g_i + root_offset (not g_i): a contact that has
  /// just opened with g_i = 0 up to round-off starts with a strictly positive root function, so
  /// CVODE cannot lose a sign change that starts at t0 (it deactivates roots that are exactly 0
  /// at t0). Must be below gap_tolerance.
  double root_offset = 1e-12;
  /// Guard root on gamma_i of every open contact (its zero is a local minimum of g_i). A gap
  /// that dips below zero and comes back within one CVODE step shows no sign change at the step
  /// ends; the guard's root search evaluates g_i inside the step and exposes the crossing (and
  /// if g_i < 0 at the minimum itself, the crossing is bisected on the interpolant). Turning it
  /// off only serves to demonstrate the miss (tests).
  bool grazing_guard = true;
  /// Contacts whose post-impact constraint velocity is at most this fraction of the run's
  /// velocity scale count as gamma+ = 0: candidates for persistent contact.
  double contact_velocity_tolerance = 1e-10;
  /// Accumulation (Zeno) cut-off: an impact with |gamma_i-| below this fraction of the run's
  /// velocity scale (the largest impact velocity so far, or |gamma(0)|) ends the sequence: the
  /// impact is made completely inelastic on that contact and the contact passes to persistent
  /// contact. See docs/simulation.md for the error this cut-off makes.
  double zeno_velocity_tolerance = 1e-5;
  /// Contact forces lambda_i below this fraction of the force scale count as zero when the
  /// acceleration-level LCP decides which contacts stay closed.
  double force_tolerance = 1e-10;
  /// A run stops with an error naming the time if more than this many events fall into one
  /// simulated second (sliding window): a run never hangs.
  int max_events_per_second = 20000;
  /// LCP options for every impact and contact-force problem.
  laws::LcpOptions lcp;
};

/// Throws laws::InputError whose field() is the option's path in SimulationOptions
/// ("integrator.rtol", "dt_output", ...) unless every option is finite and in range.
void validateSimulationOptions(const SimulationOptions& options);

}  // namespace impactkit::core
