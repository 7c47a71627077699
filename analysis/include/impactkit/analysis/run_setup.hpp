#pragma once
/// \file
/// \brief The assembly and validation of a simulate/observe run from its front end's options
/// (the CLI's flags, the Python module's keywords): one function per command, so that both front
/// ends check the same things in the same order and name the same field paths
/// (laws::InputError: "t_end", "integrator.*", "master", "slave", "slave.q0",
/// "slave_options.*", "measurement.latency_compensation"; cli/field_flags.cpp names their flags).

#include <Eigen/Core>
#include <optional>
#include <string>

#include "impactkit/analysis/run_directory.hpp"
#include "impactkit/core/engine/slave_simulation.hpp"
#include "impactkit/core/integrators/integrator_options.hpp"
#include "impactkit/core/io/event_log.hpp"
#include "impactkit/core/model/linear_lagrangian_system.hpp"

namespace impactkit::analysis {

/// The integrator's names as a front end takes them (the defaults are the CLI's).
struct IntegratorNames {
  std::string method = "adams";         ///< integrator.method: adams | bdf
  std::string kind = "cvode";           ///< integrator.kind: cvode | exact | timestep
  std::string scheme = "v-preserving";  ///< integrator.time_stepping.scheme
};

/// Checks the horizon (InputError "t_end" unless finite and > 0), parses `names` into
/// options.integrator (method, kind, time_stepping.scheme) and validates the whole
/// (core::validateSimulationOptions).
void checkRunOptions(double t_end, const IntegratorNames& names, core::SimulationOptions& options);

/// simulate's request (mode Simulate, the system's master state, t_end, options); InputError
/// "master" when the system has no master initial state. Output, figure, label, progress and
/// stop are the caller's.
[[nodiscard]] RunRequest simulateRequest(const core::LinearLagrangianSystem& system, double t_end,
                                         const core::SimulationOptions& options);

/// The window gate's parameters as a front end takes them (the CLI's --gating-window,
/// --gating-floor, --gating-memory, --gating-reopen, --gating-move, --gating-fill and
/// --gating-sync-v): the switches as text, the defaults core::GatingOptions'.
struct GateSettings {
  double window = core::GatingOptions{}.ratio;      ///< GatingOptions::ratio, W
  double floor = core::GatingOptions{}.floor;       ///< GatingOptions::floor
  int memory = core::GatingOptions{}.memory;        ///< GatingOptions::memory
  int reopen = core::GatingOptions{}.reopen_after;  ///< GatingOptions::reopen_after
  std::string move = "off";                         ///< GatingOptions::move: on | off
  std::string fill = "off";                         ///< GatingOptions::fill: on | off
  double sync_v = core::GatingOptions{}.sync_v;     ///< GatingOptions::sync_v
};

/// The gate of `kind` with `settings` (the gate of Section 7's observer, docs/robustness.md):
/// the switches parsed (core::gatingSwitchFromString: InputError "slave_options.gating.move",
/// then ".fill"), the numbers as given (core::validateGating checks them against the system).
[[nodiscard]] core::GatingOptions gatingOptions(core::GatingKind kind,
                                                const GateSettings& settings);

/// What observe takes beyond the run options.
struct ObserveSetup {
  std::optional<Eigen::VectorXd> slave_q0, slave_u0;  ///< none: the system's (else zeros)
  std::optional<laws::ImpactLawKind> slave_law;       ///< none: the system's
  core::GatingOptions gating;
  /// D (analysis::compensateLatency): the given log is shifted by it; needs `events`.
  double latency_compensation = 0.0;
  /// A measured event log the slave replays (mode ObserveLog); none: a master run (Observe).
  std::optional<core::EventLog> events;
};

/// observe's request: validates the gate (core::validateGating), D, their pairing with `events`,
/// the slave state (core::validate's rules: dimensions, finite energies, a finite V0 against
/// the master), and the master state's presence (InputError "master") when there is no log.
/// With a log, setup.events is replaced by its latency-compensated copy and the request's `log`
/// points to it: `setup` must outlive the request.
[[nodiscard]] RunRequest observeRequest(const core::LinearLagrangianSystem& system,
                                        ObserveSetup& setup, double t_end,
                                        const core::SimulationOptions& options);

}  // namespace impactkit::analysis
