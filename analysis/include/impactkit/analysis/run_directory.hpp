#pragma once
/// \file
/// \brief One simulate/observe run into an output directory: the run itself (master, observer,
/// or slave replaying a log), trajectory.csv streamed in whole lines, events.csv and
/// summary.json written atomically, and the figure rendered by gnuplot.

#include <filesystem>
#include <optional>
#include <string>

#include "impactkit/analysis/observer_result.hpp"
#include "impactkit/core/event_log.hpp"
#include "impactkit/core/integrator_options.hpp"
#include "impactkit/core/linear_lagrangian_system.hpp"
#include "impactkit/core/simulation_result.hpp"
#include "impactkit/core/slave_simulation.hpp"

namespace impactkit::analysis {

enum class RunMode {
  Simulate,   ///< the master alone
  Observe,    ///< master and slave (the observer of Section 7)
  ObserveLog  ///< the slave alone, driven by a given event log
};

struct RunRequest {
  RunMode mode = RunMode::Observe;
  std::optional<core::InitialState> master;  ///< Simulate, Observe
  std::optional<core::InitialState> slave;   ///< Observe, ObserveLog
  const core::EventLog* log = nullptr;       ///< ObserveLog
  double t_end = 0.0;
  core::SimulationOptions options;
  core::SlaveOptions slave_options;
  std::filesystem::path out_dir;
  std::string system_label;
  bool figure = true;
  core::ProgressSink progress;
};

struct RunOutcome {
  core::SimulationResult result;
  ObserverSummary summary;
  double wall_time_s = 0.0;
};

/// Runs and writes every output file. Throws what the run throws (the trajectory written so far
/// stays, whole lines only), std::runtime_error for file or gnuplot failures.
[[nodiscard]] RunOutcome runToDirectory(const core::LinearLagrangianSystem& system,
                                        const RunRequest& request);

}  // namespace impactkit::analysis
