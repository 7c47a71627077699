#pragma once
/// \file
/// \brief One simulate/observe run into an output directory: the run itself (master, observer,
/// or slave replaying a log), trajectory.csv streamed in whole lines, events.csv and
/// summary.json written atomically, and the figure rendered by gnuplot. A run that stops early
/// (a numerical failure or a stop request) still leaves a valid directory: the trajectory up to
/// the last good sample and summary.json with "status": "incomplete" or "interrupted".

#include <atomic>
#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "impactkit/analysis/observer_result.hpp"
#include "impactkit/core/engine/simulation_result.hpp"
#include "impactkit/core/engine/slave_simulation.hpp"
#include "impactkit/core/integrators/integrator_options.hpp"
#include "impactkit/core/io/event_log.hpp"
#include "impactkit/core/model/linear_lagrangian_system.hpp"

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
  /// The D the given log was shifted by (analysis::compensateLatency; reported in summary.json).
  double latency_compensation = 0.0;
  /// The run directory; empty: a run in memory (no file is written or removed; the figure is
  /// not drawn), its results in RunOutcome and `table`.
  std::filesystem::path out_dir;
  std::string system_label;
  bool figure = true;
  core::ProgressSink progress;
  /// Polled at every sample (e.g. set by a SIGINT handler); once true the run stops at the next
  /// sample and runToDirectory throws RunInterrupted. Null: the run is never stopped.
  const std::atomic<bool>* stop = nullptr;
  /// Every sample's row (trajectory.csv's columns) is appended here; null: none.
  RunTable* table = nullptr;
};

/// A run that ended before t_end. trajectory.csv holds every sample up to t_reached (whole
/// lines), summary.json is written with "status" ("incomplete" or "interrupted"), "t_reached",
/// "error" and the state at t_reached (q_m_end, ...); events.csv holds the events up to the
/// last sample (streamed in whole lines; "events_streamed" in summary.json counts them), never a
/// line of an earlier run. A laws::NumericalError: the
/// front end handles RunInterrupted itself (an interrupt is no failure), RunFailed is one.
class RunStopped : public laws::NumericalError {
 public:
  RunStopped(const std::string& message, double t_reached)
      : laws::NumericalError(message), t_reached_(t_reached) {}
  /// Time of the last good sample (the last line of trajectory.csv).
  [[nodiscard]] double tReached() const { return t_reached_; }

 private:
  double t_reached_;
};

/// A numerical failure (CVODE, an LCP, the event cap, a NaN/Inf in the state): the message is
/// one line with the failure, the simulated time and the last good state.
class RunFailed : public RunStopped {
 public:
  using RunStopped::RunStopped;
};

/// The run stopped because RunRequest::stop was set.
class RunInterrupted : public RunStopped {
 public:
  using RunStopped::RunStopped;
};

struct RunOutcome {
  core::SimulationResult result;
  ObserverSummary summary;
  /// summary.json's text, as written (also for a run in memory).
  std::string summary_json;
  double wall_time_s = 0.0;
};

/// Every file runToDirectory may write in its directory (trajectory.csv, events.csv,
/// summary.json, figure.*): each is removed when a run starts (prepareOutputDirectory).
[[nodiscard]] std::vector<std::string> runDirectoryFiles();

/// Runs and writes every output file. A run that stops early throws RunFailed or RunInterrupted
/// after writing the partial summary atomically; std::invalid_argument (bad input found by the
/// engine) passes through unchanged; core::IoError for file failures (std::runtime_error for a
/// gnuplot failure). Every
/// sample is checked for NaN/Inf (the engine does not check its state): a non-finite one is a
/// RunFailed and is not written.
[[nodiscard]] RunOutcome runToDirectory(const core::LinearLagrangianSystem& system,
                                        const RunRequest& request);

}  // namespace impactkit::analysis
