#pragma once
/// \file
/// \brief The continuation study (`impactkit continue`, Python's impactkit.continuation): a
/// periodic orbit of the stroboscopic map P_k, G(x, p) = P_k(x; p) - x = 0, followed in one
/// parameter by pseudo-arclength continuation with its period doublings, folds, Neimark-Sacker
/// points and grazings located (analysis/continuation.hpp, docs/periodic.md). The request as a
/// front end gives it, checked and run by the functions both front ends call, in the CLI's
/// order: the options, the parameter on the system, the first orbit's guess, the directory,
/// branches.csv written as the points come, summary.json, the figure.

#include <Eigen/Core>
#include <atomic>
#include <cstddef>
#include <filesystem>
#include <functional>
#include <string>

#include "impactkit/analysis/continuation.hpp"
#include "impactkit/analysis/study_setup.hpp"
#include "impactkit/core/model/system_description.hpp"

namespace impactkit::analysis {

/// What a front end asks for (the defaults are the CLI's).
struct ContinuationStudyRequest {
  /// The continuation's options; `continuation.parameter` is set from `parameter` and
  /// `continuation.on_point` is the study's own (prepareContinuationStudy).
  ContinuationOptions continuation;
  /// The parameter's name (parseSystemParameter; field "continuation.parameter").
  std::string parameter;
  /// The first orbit's guess: x0 (field "guess.x0"), else the master after transient_periods
  /// forcing periods at `from` (periodicInitialGuess; from_run is not offered by continue).
  PeriodicGuessSetup guess;
  /// The study's directory (branches.csv, summary.json, branches.png/.svg), owned by the run;
  /// empty: no files (the outcome holds their texts).
  std::filesystem::path out;
  bool figure = true;        ///< with out: render branches.png / .svg (gnuplot)
  std::string command_line;  ///< summary.json's run.command_line
  /// Polled after each point: once true the continuation stops (the outcome is interrupted;
  /// branches.csv and summary.json keep the points so far, no figure). nullptr: never.
  const std::atomic<bool>* stop = nullptr;
  /// Called after each point has been added (and, with out, written to branches.csv) with the
  /// number of points so far: progress.
  std::function<void(const ContinuationPoint&, std::size_t points)> on_point;
  /// Called when a long phase starts: "running the transient", "continuing", "writing".
  std::function<void(const std::string&)> on_phase;
};

/// What the study produced (summary.json and branches.csv hold all of it).
struct ContinuationStudyOutcome {
  ContinuationResult result;  ///< result.interrupted: stopped by `stop`
  std::string branches_csv;   ///< branches.csv's text (header and one row per point)
  std::string summary_json;   ///< summary.json's text
  std::size_t points = 0;     ///< rows of branches.csv
};

/// Sets request.continuation.parameter from request.parameter and the tangent's grazing
/// tolerance from the orbit's grazing velocity tolerance, and validates the options
/// (validateContinuationOptions): laws::InputError naming the field. Needs no system: a front
/// end calls it before loading one (runContinuationStudy calls it again).
void prepareContinuationStudy(ContinuationStudyRequest& request);

/// The study on `system`: prepareContinuationStudy, the parameter checked on the system
/// (checkSystemParameter, systemAtParameter at `from`: InputError), the guess
/// (periodicInitialGuess), the directory owned (prepareOutputDirectory; core::IoError),
/// continuePeriodicOrbit with branches.csv rewritten atomically after each point, summary.json,
/// and unless interrupted or figure is false the figure (analysis::GnuplotError after every
/// data file is written). The first orbit not found is a PeriodicOrbitError.
[[nodiscard]] ContinuationStudyOutcome runContinuationStudy(
    const core::SystemDescription& system, const ContinuationStudyRequest& request);

}  // namespace impactkit::analysis
