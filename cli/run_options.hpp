#pragma once
// Options shared by `impactkit simulate` and `impactkit observe`: the system, the horizon, the
// integrator and event tolerances, the output directory, progress on stderr.

#include <CLI/CLI.hpp>
#include <string>
#include <utility>
#include <vector>

#include "cli_support.hpp"
#include "impactkit/analysis/run_directory.hpp"
#include "impactkit/core/integrator_options.hpp"

namespace impactkit::cli {

struct RunOptions {
  SystemSource source;
  double t_end = 0.0;
  core::SimulationOptions sim;
  std::string method = "adams";
  std::string integrator = "cvode";
  std::string scheme = "v-preserving";  // --scheme (time stepper)
  std::string out_dir;
  bool quiet = false;
  bool no_figure = false;

  void addOptions(CLI::App& cmd);
  /// Validates the numbers (BadInput naming the option) and fills sim.integrator.method and .kind.
  void check();
  /// A progress sink printing "t = .. s, N events, R simulated s per wall s" on stderr at most
  /// every 2 s of wall time (nothing with --quiet).
  [[nodiscard]] core::ProgressSink progress() const;
};

/// core::validateSimulationOptions, its std::invalid_argument turned into BadInput with the
/// library's option name (e.g. "integrator.rtol") replaced by the command's flag from `flags`
/// (pairs library name, flag).
void checkSimulationOptions(const core::SimulationOptions& options,
                            const std::vector<std::pair<std::string, std::string>>& flags);

/// Turns a run's outcome into the final stderr line (unless quiet) and exit code 0.
int reportRun(const analysis::RunOutcome& outcome, const RunOptions& o);

}  // namespace impactkit::cli
