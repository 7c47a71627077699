#pragma once
/// \file
/// \brief The master: the system with geometric unilateral constraints g >= 0 (eqs. 8-9, 22,
/// 24-25), simulated event-driven (CVODE smooth phases, impacts by the system's impact law,
/// persistent contact by the acceleration-level LCP, accumulation points passed through).
/// docs/simulation.md describes the algorithm.

#include "impactkit/core/engine/simulation_result.hpp"
#include "impactkit/core/integrators/integrator_options.hpp"
#include "impactkit/core/model/linear_lagrangian_system.hpp"

namespace impactkit::core {

/// Simulates the master from `initial` (t = 0) to t_end. Every event goes to the log; samples
/// and progress go to the hooks. Throws SimulationError (naming the time) or IntegratorError.
[[nodiscard]] SimulationResult simulateMaster(const LinearLagrangianSystem& system,
                                              const InitialState& initial, double t_end,
                                              const SimulationOptions& options = {},
                                              const RunHooks& hooks = {});

/// The automatic CVODE step cap of IntegratorOptions::max_step = 0: 1/8 of the shortest period
/// of the undamped natural frequencies and the forcing/gap-offset frequencies.
[[nodiscard]] double automaticMaxStep(const LinearLagrangianSystem& system);

}  // namespace impactkit::core
