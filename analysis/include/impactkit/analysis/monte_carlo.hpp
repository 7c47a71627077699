#pragma once
/// \file
/// \brief Monte-Carlo studies of attractive incremental stability (Definition 1, Theorem 1):
/// many slaves, each driven by a master's event log alone, from random initial conditions.
///
/// Reproducible: the random stream of trial i depends only on (seed, i) (a SplitMix64 hash of
/// the pair seeds its own generator), and `results` in summary.json is computed from the trials
/// sorted by index, so it is identical for any thread count and completion order. Nothing is
/// lost: every finished trial is appended to trials.jsonl as one whole, flushed line, and
/// `resume` runs only the trials missing there.

#include <Eigen/Core>
#include <atomic>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "impactkit/analysis/study_runner.hpp"
#include "impactkit/core/engine/simulation_result.hpp"
#include "impactkit/core/engine/slave_simulation.hpp"
#include "impactkit/core/integrators/integrator_options.hpp"
#include "impactkit/core/model/system_description.hpp"
#include "impactkit/laws/errors.hpp"

namespace impactkit::analysis {

/// A master parameter drawn uniformly from [lo, hi] (`--vary KEY=lo:hi`). Keys:
/// `restitution` (every contact), `forcing_amplitude` (a factor on f), `forcing_omega` (every
/// harmonic of f), `damping_scale` (a factor on C), `master.q0.I`, `master.u0.I` (component I).
struct ParameterRange {
  std::string key;
  double lo = 0.0, hi = 0.0;
};
/// Parses "KEY=lo:hi"; throws laws::InputError (field "monte_carlo.vary") naming the text.
[[nodiscard]] ParameterRange parseParameterRange(const std::string& text, int dofs);

/// Negative controls (the report says what fails and how).
enum class NegativeControl {
  None,
  NewtonSlave,  ///< the slave uses the Newton law (Section 4.1: not compatible with switched
                ///< constraints)
  HoldClosed    ///< chi breaks Assumption A1: a contact is held closed forever from a time on
};

/// How the slaves of a study are integrated (docs/montecarlo.md, "Two paths").
enum class MonteCarloPath {
  /// core::EnsembleSlaves: one plan per master (its instants, its shared free-flow
  /// transitions), the trials of a master advanced as column blocks. V is evaluated on the same
  /// output grid as the per-trial path, so every field of trials.jsonl keeps its definition.
  /// Needs the exact or the cvode integrator (the master's run); the slaves are exact.
  Ensemble,
  /// One simulateSlave per trial with options.simulation (the independent cross-check).
  PerTrial
};

/// The montecarlo name of the studies' distributor (study_runner.hpp): rank r runs the chunks
/// of trials at positions r, r + R, ... of the list still to do; since a trial depends only on
/// (seed, index), `results` does not depend on R.
using TrialDistributor = StudyDistributor;

/// The largest MonteCarloOptions::threads: 4 x the hardware threads (at least 4).
[[nodiscard]] int maxMonteCarloThreads();

struct MonteCarloOptions {
  int trials = 100;  ///< >= 1
  double t_end = 200.0;
  std::uint64_t seed = 1;
  /// Worker threads per process: 0 = one per hardware thread, otherwise 1..maxMonteCarloThreads()
  /// (4 x std::thread::hardware_concurrency(): more only adds stacks and contention).
  int threads = 0;
  /// Slave initial state (q0, u0), 2f components, drawn around the center (the system's slave
  /// state, or the master's with center_on_master): uniform in center + [lo_k, hi_k] (box), or
  /// center + N(0, sigma_k^2) (gaussian). Exactly one of box / sigma is non-empty.
  std::vector<std::pair<double, double>> box;
  std::vector<double> sigma;
  bool center_on_master = false;
  std::vector<ParameterRange> vary;
  /// How many consecutive trials share one master (its run and event log). 0: all of them when
  /// nothing is varied, 1 otherwise.
  int trials_per_master = 0;
  /// Pairs of slaves per master followed under the same chi (Theorem 1 is about any two slave
  /// solutions): their V must be non-increasing and tend to zero.
  int pairs = 0;
  /// A trial is synchronised from the first grid time after which V <= sync_tolerance * V0 holds
  /// to the end.
  double sync_tolerance = 1e-6;  ///< in (0, 1e-2]
  NegativeControl control = NegativeControl::None;
  int hold_contact = 0;
  double hold_from = 0.0;
  core::SimulationOptions simulation;
  /// Pairs (`pairs`) always run per trial.
  MonteCarloPath path = MonteCarloPath::Ensemble;
  bool resume = false;
  bool figure = true;  ///< run gnuplot for sync_times.png/svg and envelope.png/svg
  /// Progress (the root only): (lines appended to trials.jsonl in this run, trials and pairs
  /// this run has to do), once with 0 at the start and after every finished trial. Calls are
  /// serialised (made under the lock that writes trials.jsonl, from a worker thread or the
  /// calling one) and must be quick; the library draws nothing (cli/progress.hpp does).
  std::function<void(std::size_t done, std::size_t total)> on_progress;
  std::filesystem::path out;
  std::string command_line;
  /// Set from outside (e.g. a signal handler) to stop taking new trials; finished ones are kept.
  const std::atomic<bool>* stop = nullptr;
  /// Several processes share the study (see TrialDistributor); nullptr: this process alone.
  TrialDistributor* distributor = nullptr;
};

struct MonteCarloOutcome {
  int trials_done = 0;    ///< in trials.jsonl, this run and earlier ones
  int trials_failed = 0;  ///< status "error"
  bool complete = false;  ///< every trial is in trials.jsonl
  double fraction_synchronized = 0.0;
  int ranks = 1;  ///< processes that shared the study (every rank returns the root's outcome)
};

/// Every file a study may write in its directory (study.json, trials.jsonl, summary.json,
/// report.md, the figures and their data): removed when a study starts, except trials.jsonl
/// and study.json on resume.
[[nodiscard]] std::vector<std::string> monteCarloFiles();

/// Runs the study into options.out (study.json, trials.jsonl, summary.json, report.md,
/// sync_times.png/svg, envelope.png/svg). study.json is the study's fingerprint (the system's
/// content hash and every option that changes results): `resume` refuses (laws::InputError, field
/// "monte_carlo.resume", naming the first differing key and both values) a directory of another
/// study, or one with trials.jsonl and no study.json. Throws laws::InputError on bad options
/// (field "monte_carlo.<member>", e.g. "monte_carlo.trials"; the simulation's own paths,
/// "integrator.rtol", for options.simulation) and core::IoError on I/O failures; a failing trial is
/// recorded, not thrown. With options.distributor every rank calls it with the same arguments; a
/// failure the root finds (e.g. trials.jsonl exists without resume) is thrown on every rank, so
/// none waits forever.
[[nodiscard]] MonteCarloOutcome runMonteCarlo(const core::SystemDescription& system,
                                              const MonteCarloOptions& options);

/// The SplitMix64 hash: the seed of the random stream of (seed, stream, index).
[[nodiscard]] std::uint64_t streamSeed(std::uint64_t seed, std::uint64_t stream,
                                       std::uint64_t index);

/// Wilson score interval for k successes in n trials at z (1.96: 95 %).
[[nodiscard]] std::pair<double, double> wilsonInterval(int k, int n, double z = 1.96);

}  // namespace impactkit::analysis
