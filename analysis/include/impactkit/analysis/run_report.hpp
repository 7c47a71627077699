#pragma once
/// \file
/// \brief The machine-readable record of a simulate/observe run: events.csv and summary.json
/// (fields in docs/simulation.md), both written atomically.

#include <filesystem>
#include <string>

#include "impactkit/analysis/observer_result.hpp"
#include "impactkit/core/engine/simulation_result.hpp"
#include "impactkit/core/engine/slave_simulation.hpp"
#include "impactkit/core/integrators/integrator_options.hpp"
#include "impactkit/core/model/linear_lagrangian_system.hpp"

namespace impactkit::analysis {

struct RunReport {
  std::string command;                ///< "simulate" | "observe"
  std::string system;                 ///< system name or file
  std::string slave_law;              ///< "poisson" | "newton" (observe only)
  bool events_from_file = false;      ///< the slave replayed a given log
  core::GatingOptions gating;         ///< the slave's gate (observe only)
  double latency_compensation = 0.0;  ///< D the given log was shifted by (observe --events)
  double wall_time_s = 0.0;
};

/// summary.json's text: t_end, V0, V_end, V_at, max_V_increase, max_V_increase_t,
/// impacts_per_contact, accumulations, sync_time, q_m_end, u_m_end, q_m_at, u_m_at,
/// first_impacts, cvode, wall_time_s and more (V fields only when V exists).
[[nodiscard]] std::string summaryJson(const core::LinearLagrangianSystem& system,
                                      const core::SimulationResult& result,
                                      const ObserverSummary& summary,
                                      const core::SimulationOptions& options,
                                      const RunReport& report);

/// The gate's decisions as CSV: "t,contact,gap,window,decision", decision accepted | rejected,
/// full precision, window "inf" during the warm-up.
[[nodiscard]] std::string gateCsv(const core::SlaveReport& slave);

/// Writes `dir`/events.csv and `dir`/summary.json atomically.
void writeRunReport(const std::filesystem::path& dir, const core::LinearLagrangianSystem& system,
                    const core::SimulationResult& result, const ObserverSummary& summary,
                    const core::SimulationOptions& options, const RunReport& report);

}  // namespace impactkit::analysis
