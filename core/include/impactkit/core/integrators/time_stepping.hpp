#pragma once
/// \file
/// \brief The fixed-step time steppers of IntegratorKind::TimeStep (issue 5, section 2): the
/// V-preserving scheme (trapezoidal half step, the continuous impact law at the midpoint on the
/// master's predicted closed set, trapezoidal half step) and the standard Moreau-Jean
/// theta-method, for the master, the observer (master + slave) and the slave driven by a log.
///
/// simulateMaster / simulateObserver / simulateSlave dispatch here when
/// SimulationOptions::integrator.kind == IntegratorKind::TimeStep; these functions are the same
/// entry points, callable directly. docs/simulation.md ("Time stepping") states the algorithm,
/// the event-log rule and the sampling rule; docs/theory.md the discrete V argument.

#include "impactkit/core/engine/simulation_result.hpp"
#include "impactkit/core/engine/slave_simulation.hpp"
#include "impactkit/core/integrators/integrator_options.hpp"
#include "impactkit/core/io/event_log.hpp"
#include "impactkit/core/model/linear_lagrangian_system.hpp"

namespace impactkit::core {

/// The master alone, time-stepped with options.integrator.time_stepping. Throws
/// std::invalid_argument for bad options or initial states, SimulationError (naming the time)
/// for a non-finite state or too many events, laws::LcpError from an impact.
[[nodiscard]] SimulationResult timeStepMaster(const LinearLagrangianSystem& system,
                                              const InitialState& initial, double t_end,
                                              const SimulationOptions& options = {},
                                              const RunHooks& hooks = {});

/// Master and slave together: the slave uses the master's closed set of every step (chi) and
/// its own impact law; the error state (e, v) is stepped as a state of its own.
[[nodiscard]] SimulationResult timeStepObserver(const LinearLagrangianSystem& system,
                                                const InitialState& master,
                                                const InitialState& slave, double t_end,
                                                const SimulationOptions& options = {},
                                                const SlaveOptions& slave_options = {},
                                                const RunHooks& hooks = {});

/// The slave alone driven by an event log: the closed set of step [t_k, t_k + h) is every
/// contact with an impact, accumulation or close entry in the step, or closed after the
/// step's last entry (EventLog::closedAfter). A log written by timeStepObserver with the same
/// step reproduces the observer's closed sets exactly.
[[nodiscard]] SimulationResult timeStepSlave(const LinearLagrangianSystem& system,
                                             const EventLog& log, const InitialState& slave,
                                             double t_end, const SimulationOptions& options = {},
                                             const SlaveOptions& slave_options = {},
                                             const RunHooks& hooks = {});

}  // namespace impactkit::core
