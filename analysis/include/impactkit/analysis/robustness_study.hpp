#pragma once
/// \file
/// \brief The noise-level study of the observer (issue 17, `impactkit robustness`): for each
/// noise kind and level (analysis::MeasurementModel) and each gate (core::GatingKind), a
/// Monte-Carlo over slave initial states and noise seeds. One master run per study (its log and
/// grid samples shared by every trial); trial i of a sub-study corrupts that log
/// (corruptEventLog, noise seed streamSeed(seed, 4, i)) and replays the slave from it
/// (core::simulateSlave with the gate, as `observe --events` does), from the initial state
/// montecarlo draws for trial i (streamSeed(seed, 2, i), center + uniform box). V is eq. 47 formed
/// from the master's and the slave's grid samples. Reported per level: quantiles of the V floor
/// (median of V over the last `tail_fraction` of the run), the fraction of trials that reach
/// V <= v_sync (and stay there to the end), the median time at which they do, the worst V
/// increase between consecutive grid samples; per kind and gate the least-squares slope of
/// log10 V_floor on log10 level (docs/robustness.md, "Expected small-noise slopes": 2 for jitter
/// and latency) with its 95 % confidence interval.
///
/// Reproducible: a trial depends only on (seed, sub-study, trial index), so any trial
/// regenerates alone and the results do not depend on the thread count. Every finished trial is
/// one flushed line of trials.jsonl; study.json is the study's fingerprint; `resume` runs only
/// the missing trials and refuses another study's directory.

#include <Eigen/Core>
#include <atomic>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "impactkit/analysis/measurement_model.hpp"
#include "impactkit/core/engine/slave_simulation.hpp"
#include "impactkit/core/integrators/integrator_options.hpp"
#include "impactkit/core/model/system_description.hpp"

namespace impactkit::analysis {

class StudyDistributor;  // study_runner.hpp

/// The noise kinds of the study, each one MeasurementModel parameter:
/// jitter (Gaussian sigma), miss (p_miss), false-rate (lambda_false), latency (d),
/// dead-time (T_d), swap (p_swap).
[[nodiscard]] const std::vector<std::string>& robustnessKinds();
/// The MeasurementModel with parameter `kind` set to `level` and every other one 0; throws
/// laws::InputError("robustness.noise") for an unknown kind.
[[nodiscard]] MeasurementModel noiseModel(const std::string& kind, double level);

/// One noise kind and its levels (each level is a sub-study; level 0 is the noiseless log).
struct NoiseLevels {
  std::string kind;
  std::vector<double> levels;
};

struct RobustnessOptions {
  std::vector<NoiseLevels> noise;  ///< at least one kind with at least one level
  std::vector<core::GatingKind> gating{core::GatingKind::None};  ///< each gate is a sub-study
  core::GatingOptions gate;  ///< ratio, floor, memory of the window gate (kind ignored)
  int trials = 10;           ///< per sub-study, >= 1
  double t_end = 300.0;
  std::uint64_t seed = 1;
  int threads = 0;  ///< 0: one per hardware thread; else 1..maxMonteCarloThreads()
  /// Slave initial state = the system's slave state + uniform offsets in [lo_k, hi_k] (2f
  /// intervals, q then u), as montecarlo draws them; empty: the system's slave state itself.
  std::vector<std::pair<double, double>> box;
  double tail_fraction = 1.0 / 3.0;    ///< the floor: median of V over [(1 - f) T, T], f in (0, 1]
  double v_sync = 1e-6;                ///< "reached": V <= v_sync from some grid time to the end
  int envelope_points = 101;           ///< V(t) per trial at this many grid instants (>= 2)
  core::SimulationOptions simulation;  ///< master and slaves (exact integrator by default)
  bool resume = false;
  bool figure = true;
  std::function<void(std::size_t done, std::size_t total)> on_progress;
  std::filesystem::path out;
  std::string command_line;
  const std::atomic<bool>* stop = nullptr;
  /// Several processes share the study (study_runner.hpp; the CLI's MPI ranks), each calling
  /// with the same arguments; the root alone writes. nullptr: this process alone.
  StudyDistributor* distributor = nullptr;
};

struct RobustnessOutcome {
  int trials_done = 0;  ///< in trials.jsonl (this run and earlier ones)
  int trials_failed = 0;
  bool complete = false;
};

/// A least-squares line y = a + b x with the 95 % confidence half-width of b,
/// t_{0.975, n-2} se(b) (Boost.Math's Student t quantile); half_width NaN when n < 3.
struct SlopeFit {
  double slope = 0.0, intercept = 0.0, half_width = 0.0;
  int points = 0;
};
[[nodiscard]] SlopeFit fitLine(const std::vector<double>& x, const std::vector<double>& y);

/// Every file the study may write in its directory.
[[nodiscard]] std::vector<std::string> robustnessFiles();

/// Runs the study into options.out (study.json, trials.jsonl, summary.json, report.md,
/// floor.png/svg, vt.png/svg). Throws laws::InputError (field "robustness.<member>") for bad
/// options, "monte_carlo.resume" for a mismatched study (naming the first differing field),
/// core::IoError on I/O failures; a failing trial is recorded, not thrown.
[[nodiscard]] RobustnessOutcome runRobustnessStudy(const core::SystemDescription& system,
                                                   const RobustnessOptions& options);

}  // namespace impactkit::analysis
