#pragma once
/// \file
/// \brief The measure run (`impactkit measure`, Python's impactkit.measure): the event log chi(t)
/// an imperfect collision sensor reports (measurement_model.hpp, docs/robustness.md), from a
/// true log that is given or is the master's, simulated event-driven (eqs. 8-9). The request as
/// a front end gives it, checked and run by the functions both front ends call, in the CLI's
/// order: the model, the true log, the corruption, the three files.

#include <atomic>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>

#include "impactkit/analysis/measurement_model.hpp"
#include "impactkit/core/io/event_log.hpp"
#include "impactkit/core/model/linear_lagrangian_system.hpp"

namespace impactkit::analysis {

/// What a front end asks for (the defaults are the CLI's).
struct MeasureRequest {
  MeasurementModel model;  ///< model.jitter_kind is set from jitter_kind (checkMeasureRequest)
  std::string jitter_kind = "gaussian";  ///< field "measurement.jitter_kind"
  std::uint64_t seed = 1;                ///< of the counter-based draws
  /// The horizon (field "measurement.t_end"): the master's run, the spurious process and the
  /// record's end. None: the true log's last event (a true log is then required).
  std::optional<double> t_end;
  /// The true log in memory; else, when not empty, read from this CSV (t,contact,kind[,
  /// gamma_minus,gamma_plus]; field "measurement.events"); neither: the master is simulated from
  /// the system's master state over t_end.
  std::optional<core::EventLog> events;
  std::filesystem::path events_file;
  std::string integrator = "cvode";  ///< the master's: cvode | exact (field "integrator.kind")
  /// The measured events.csv (readable by observe's events); the truth goes to
  /// <out>.truth.csv and the record to <out>.record.csv (<out> without its ".csv"). Empty: no
  /// files.
  std::filesystem::path out;
  /// Polled by the master's run (CVODE's callbacks and each event): once true the run throws
  /// core::RunStopped and nothing is written. nullptr: never.
  const std::atomic<bool>* stop = nullptr;
  /// Called when a phase starts: "reading or simulating the true log", "corrupting the log",
  /// "writing".
  std::function<void(const std::string&)> on_phase;
};

/// What the run produced (the three files hold all of it).
struct MeasureOutcome {
  core::EventLog truth;    ///< the true log (read, given or simulated)
  CorruptedLog corrupted;  ///< the measured log, the record and the counts
  double t_end = 0.0;      ///< the horizon used
};

/// The request's checks that need no system, in the CLI's order: the jitter kind (into
/// model.jitter_kind) and a given horizon (finite, > 0); laws::InputError naming the field.
void checkMeasureRequest(MeasureRequest& request);

/// The run on `system`: checkMeasureRequest, the model against the system's contacts
/// (validateMeasurementModel), the true log (InputError "measurement.events" for a log file
/// that cannot be read, "measurement.t_end" for a missing horizon, "master" without a master
/// state to simulate, "integrator.kind" for a time stepper), corruptEventLog, and with out the
/// three files, each written atomically (core::IoError).
[[nodiscard]] MeasureOutcome runMeasure(const core::LinearLagrangianSystem& system,
                                        const MeasureRequest& request);

/// `out` with its ".csv" replaced by `suffix` (appended when it has none): the truth's and the
/// record's files beside the measured log.
[[nodiscard]] std::filesystem::path measureSidePath(const std::filesystem::path& out,
                                                    const std::string& suffix);

}  // namespace impactkit::analysis
