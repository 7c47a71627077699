#pragma once
/// \file
/// \brief The Lyapunov study of `impactkit lyapunov`: the master's spectrum (LyapunovSpectrum on
/// core::TangentPropagator) and, optionally, the observer's convergence exponent
/// (observer_exponent.hpp), written to a run directory as it goes, checkpointed, resumable.
///
/// Files in `out`: running.csv (t, the running estimates, events so far: one line per interval
/// after the transient, streamed), checkpoint.json (atomic: the fingerprint of the study, the
/// master's state and time, the spectrum's state, running.csv's line count; in the observer's
/// phase also the observer's progress, ObserverExponentProgress), summary.json (at the
/// end, atomic), figure.png / figure.svg / figure.gp (the running estimates and the finite-time
/// histogram; histogram.csv and windows.csv are its data).
///
/// Checkpoints and restarts: every `checkpoint_every` intervals (or at the first interval end
/// after that with no contact stuck) the propagator is restarted from its own state and time and
/// the checkpoint written. The restart is part of the run, interrupted or not, so a resumed run is
/// the uninterrupted one bit for bit; it restarts only in free flight, where the state (q, u) is
/// all the engine needs. The observer's phase is checkpointed at its start, about 50 times over
/// its segments and at an interrupt; a resume continues its segments, bit for bit as well.

#include <atomic>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>

#include "impactkit/analysis/lyapunov_spectrum.hpp"
#include "impactkit/analysis/observer_exponent.hpp"
#include "impactkit/core/model/linear_lagrangian_system.hpp"
#include "impactkit/core/tangent/tangent_propagator.hpp"

namespace impactkit::analysis {

struct LyapunovStudyOptions {
  LyapunovOptions spectrum;
  core::TangentOptions tangent;
  /// Intervals between checkpoints (and restarts); 0: automatic, about 50 over the run.
  int checkpoint_every = 0;
  bool observer = false;                     ///< also the observer's convergence exponent
  ObserverExponentOptions observer_options;  ///< t_end, transient and stop are set from here
  /// A finished montecarlo study's directory: its summary.json's rate quantiles go beside the
  /// observer's exponent (empty: none). Field "lyapunov.montecarlo".
  std::filesystem::path montecarlo;
  std::filesystem::path out;
  bool resume = false;
  bool figure = true;
  std::string command_line, system_label;
  const std::atomic<bool>* stop = nullptr;
  /// (intervals done, intervals) of the spectrum, then (segments, segments) of the observer.
  std::function<void(std::size_t, std::size_t)> on_progress;
  std::function<void(const std::string&)> on_phase;  ///< "spectrum", "observer"
};

struct LyapunovStudyOutcome {
  LyapunovResult spectrum;
  std::optional<ObserverExponentResult> observer;
  bool complete = true;  ///< false: stopped (the checkpoint keeps the work; --resume)
  bool resumed = false;
  double resumed_from = 0.0;
};

/// Runs the study. Throws laws::InputError (options: `lyapunov.*`, `t_end`; a checkpoint of
/// another study: `lyapunov.resume` naming the first differing field; a bad montecarlo summary:
/// `lyapunov.montecarlo`), core::IoError for files, what the propagator and the runs throw.
LyapunovStudyOutcome runLyapunovStudy(const core::LinearLagrangianSystem& system,
                                      const core::InitialState& master,
                                      const LyapunovStudyOptions& options);

/// The summary.json value of a result (the exponents' -infinity as the string "-inf", NaN
/// uncertainties as null).
[[nodiscard]] nlohmann::json spectrumJson(const LyapunovResult& r);

}  // namespace impactkit::analysis
