#pragma once
/// \file
/// \brief The slave: a replica of the master with switched kinematic unilateral constraints
/// (eqs. 7, 26-27), driven only by the master's event log (chi(t), Definition 2).
///  - at every impact instant of the log: the slave's impact law on the contacts with chi = 1;
///  - while master contact i is closed (Close .. Open): a one-way clutch gamma_s,i >= 0, free
///    while gamma_s,i > 0, stuck with lambda_s,i >= 0 from the acceleration-level LCP once
///    gamma_s,i reaches 0, released when lambda_s,i reaches 0 or the master contact opens;
///    if gamma_s,i < 0 when chi_i switches on, the impact happens then;
///  - the slave's own gap is not constrained.

#include <optional>

#include "impactkit/core/engine/simulation_result.hpp"
#include "impactkit/core/integrators/integrator_options.hpp"
#include "impactkit/core/io/event_log.hpp"
#include "impactkit/core/model/linear_lagrangian_system.hpp"
#include "impactkit/laws/impact_law.hpp"

namespace impactkit::core {

struct SlaveOptions {
  /// The slave's impact law; default: the system's (generalized Poisson in both examples).
  /// Newton is the negative control of Section 4.1: its post-impact velocities need not be
  /// admissible, which SlaveReport counts.
  std::optional<laws::ImpactLawKind> law;
  /// gamma_s,i+ < -inadmissible_tolerance * (velocity scale) counts as inadmissible.
  double inadmissible_tolerance = 1e-9;
};

/// Master and slave together (the observer of Section 7). The master runs exactly as
/// simulateMaster runs it (same engine, nothing of the slave in its integrator), so its log and
/// samples are simulateMaster's bit for bit; the slave reads only the log. The error state
/// (e, v) = master - slave is integrated as a state of its own by a second engine that replays
/// the master's modes, jumps and samples (docs/simulation.md, "One master, whatever runs beside
/// it"). Samples: the master's (grid and event instants), not the slave's own clutch instants.
/// The time stepper (IntegratorKind::TimeStep) keeps master, slave and error state in one step
/// (its master does not depend on the slave either).
[[nodiscard]] SimulationResult simulateObserver(const LinearLagrangianSystem& system,
                                                const InitialState& master,
                                                const InitialState& slave, double t_end,
                                                const SimulationOptions& options = {},
                                                const SlaveOptions& slave_options = {},
                                                const RunHooks& hooks = {});

/// The slave alone, driven by a given event log (e.g. measured collision times): CVODE stop
/// times at every logged event.
[[nodiscard]] SimulationResult simulateSlave(const LinearLagrangianSystem& system,
                                             const EventLog& log, const InitialState& slave,
                                             double t_end, const SimulationOptions& options = {},
                                             const SlaveOptions& slave_options = {},
                                             const RunHooks& hooks = {});

}  // namespace impactkit::core
