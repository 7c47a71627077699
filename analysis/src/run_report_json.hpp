#pragma once
/// \file
/// \brief summary.json of a simulate/observe run as a JSON value (private to analysis), for the
/// run directory to complete (status, a stopped run's fields) before it is serialised once.

#include <nlohmann/json.hpp>

#include "impactkit/analysis/run_report.hpp"

namespace impactkit::analysis {

/// The value summaryJson serialises.
[[nodiscard]] nlohmann::json summaryValue(const core::LinearLagrangianSystem& system,
                                          const core::SimulationResult& result,
                                          const ObserverSummary& summary,
                                          const core::SimulationOptions& options,
                                          const RunReport& report);

}  // namespace impactkit::analysis
