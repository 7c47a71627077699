#pragma once
// Options shared by `impactkit simulate` and `impactkit observe`: the system, the horizon, the
// integrator and event tolerances, the output directory, progress on stderr.

#include <CLI/CLI.hpp>
#include <string>
#include <utility>
#include <vector>

#include "cli_support.hpp"
#include "impactkit/analysis/run_directory.hpp"
#include "impactkit/core/integrators/integrator_options.hpp"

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
  bool force = false;  // --force: run beyond analysis::RunLimits

  void addOptions(CLI::App& cmd);
  /// The run's estimated output and work against analysis::RunLimits (unless --force):
  /// analysis::RunTooLarge naming t_end and the option that sets the estimate.
  void checkLimits(const core::LinearLagrangianSystem& system, bool has_master,
                   bool has_slave) const;
  /// Validates the numbers (laws::InputError with the SimulationOptions path, BadInput for
  /// --t-end and --out) and fills sim.integrator.method, .kind and .time_stepping.scheme.
  void check();
  /// A progress sink printing "t = .. s, N events, R simulated s per wall s" on stderr at most
  /// every 2 s of wall time (nothing with --quiet).
  [[nodiscard]] core::ProgressSink progress() const;
};

/// analysis::checkRunLimits on estimateRun(...): throws analysis::RunTooLarge (the error line
/// names the command's flags and --force, cli/error_report.cpp). Does nothing with force.
void checkRunLimits(const core::LinearLagrangianSystem& system, double t_end,
                    const core::SimulationOptions& options, bool has_master, bool has_slave,
                    bool force);

/// Turns a run's outcome into the final stderr line (unless quiet) and exit code 0.
int reportRun(const analysis::RunOutcome& outcome, const RunOptions& o);

}  // namespace impactkit::cli
