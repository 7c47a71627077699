#pragma once
/// \file
/// \brief The size and the work of a run, estimated before it starts, against documented limits
/// (docs/simulation.md, "Limits of a run"): a run whose trajectory would fill the disk
/// (--dt-output 1e-9) or that cannot end (--t-end 1e300) is refused unless forced.

#include <stdexcept>
#include <string>

#include "impactkit/core/integrators/integrator_options.hpp"
#include "impactkit/core/model/linear_lagrangian_system.hpp"
#include "impactkit/laws/errors.hpp"

namespace impactkit::analysis {

/// Bytes per value of trajectory.csv in the estimate (a full-precision number and its comma).
inline constexpr double kBytesPerCsvValue = 24.0;

struct RunEstimate {
  double grid_samples = 0.0;  ///< t_end / dt_output + 1 (events add two samples each)
  int columns = 0;            ///< of trajectory.csv
  double output_bytes = 0.0;  ///< grid_samples x columns x kBytesPerCsvValue
  /// t_end / h: the time stepper's steps (h = step), or the least number of steps of CVODE and
  /// of the exact flow (h = max_step, automatic: 1/8 of the shortest period).
  double steps = 0.0;
  double step = 0.0;  ///< h
};

struct RunLimits {
  /// trajectory.csv (and the samples a run keeps): 1 GiB.
  double max_output_bytes = 1024.0 * 1024.0 * 1024.0;
  /// Integrator steps of one run: 1e8 (hours of wall time; docs/simulation.md has the rates).
  double max_steps = 1e8;
};

/// A run beyond RunLimits. field() names the options that set the estimate, as SimulationOptions
/// paths beside the horizon: "t_end, dt_output", "t_end, integrator.time_stepping.step" or
/// "t_end, integrator.max_step".
class RunTooLarge : public laws::InputError {
 public:
  using laws::InputError::InputError;
};

/// A Monte-Carlo study as a whole (docs/montecarlo.md, "Limits of a study"): each trial is within
/// RunLimits, yet 10^9 trials of it need not be.
struct StudyLimits {
  /// trials x integrator steps per trial: 1e10 (the per-trial exact path does ~1e5 steps per
  /// CPU second, the ensemble ~1e7: hours to days of wall time at the limit).
  double max_trial_steps = 1e10;
  /// trials.jsonl: 16 GiB (the estimate of trialLineBytes per trial; the 10^6-trial double-mass
  /// study of docs/benchmarks.md writes ~3 GB).
  double max_output_bytes = 16.0 * 1024.0 * 1024.0 * 1024.0;
};

/// Bytes of one trials.jsonl line in the estimate, an upper bound: kBytesPerCsvValue for each of
/// the 101 envelope values, the 4f numbers of the slave's initial state and of the parameters,
/// 30 scalar fields and the requested V instants, plus 400 bytes of keys (measured: ~2,960 bytes
/// for the double mass, f = 2).
[[nodiscard]] double trialLineBytes(int dofs);

/// Throws RunTooLarge (field "monte_carlo.trials, t_end") saying the estimate and the limit
/// unless `trials` trials of `per_trial` are within `limits`.
void checkStudyLimits(const RunEstimate& per_trial, double trials, int dofs,
                      const StudyLimits& limits = {});

/// The estimate of one run of `system` over [0, t_end] with `options`; has_master / has_slave
/// as in the run (the columns of trajectory.csv: t, kind, q, u, g of each, V and V_i).
[[nodiscard]] RunEstimate estimateRun(const core::LinearLagrangianSystem& system, double t_end,
                                      const core::SimulationOptions& options, bool has_master,
                                      bool has_slave);

/// Throws RunTooLarge saying the estimate and the limit unless `estimate` is within `limits`.
void checkRunLimits(const RunEstimate& estimate, const core::SimulationOptions& options,
                    const RunLimits& limits = {});

}  // namespace impactkit::analysis
