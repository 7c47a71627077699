// impactkit basins: a grid of initial conditions, each run to its attractor and classified by
// the periodic orbit it reaches (analysis/basins.hpp, docs/periodic.md "Basins").

#include <fmt/format.h>

#include <iostream>
#include <memory>

#include "cli_support.hpp"
#include "commands.hpp"
#include "impactkit/analysis/basins.hpp"
#include "impactkit/analysis/study_setup.hpp"
#include "interrupt.hpp"
#include "progress.hpp"
#include "study_mpi.hpp"

namespace impactkit::cli {
namespace {

struct BasinsCliOptions {
  SystemSource source;
  analysis::BasinOptions b;
  std::string x_range = "-1,1", y_range = "-1,1", resolution = "20,20";
  analysis::BasinSetup setup;  // --parameter, --value, --orbits
  std::string out;
  bool quiet = false, no_figure = false;
};

std::pair<double, double> range(const std::string& text, const std::string& flag) {
  const auto v = parseVector(text, flag);
  if (v.size() != 2) throw BadInput(flag + ": expected a,b");
  return {v(0), v(1)};
}

int runBasinsCommand(BasinsCliOptions& o) {
  // First: under mpirun, MPI_Init before anything else (and before the signal handlers below).
  const MpiSession mpi;
  checkOutOption(o.out);
  std::tie(o.b.x_lo, o.b.x_hi) = range(o.x_range, "--x-range");
  std::tie(o.b.y_lo, o.b.y_hi) = range(o.y_range, "--y-range");
  const auto r = parseVector(o.resolution, "--resolution");
  if (r.size() != 2 || r(0) != std::floor(r(0)) || r(1) != std::floor(r(1)) || r(0) > 1e7 ||
      r(1) > 1e7)
    throw BadInput("--resolution: expected NX,NY (integers)");
  o.b.nx = static_cast<int>(r(0));
  o.b.ny = static_cast<int>(r(1));
  setPhase("loading the system");
  // The system at --parameter's --value, then the orbits read on it: shared with Python.
  const auto system = analysis::basinSystem(o.setup, o.source.loadDescription());
  (void)o.source.build(system);
  analysis::readBasinOrbits(o.setup, system, o.b);
  o.b.out = o.out;
  o.b.figure = !o.no_figure;
  o.b.distributor = mpi.distributor();
  o.b.stop = &installInterruptHandlers();
  setPhase("running the grid");
  analysis::BasinOutcome outcome;
  {
    Progress progress("basins", "cells", o.quiet || mpi.rank() != 0);
    o.b.on_progress = progress.sink();
    outcome = analysis::runBasins(system, o.b);
  }
  if (mpi.rank() == 0 && !o.quiet) {  // the other ranks' outcome is rank 0's
    std::string counts;
    for (int a = 0; a < outcome.attractors; ++a)
      counts += fmt::format("{}attractor {}: {}", counts.empty() ? "" : ", ", a,
                            outcome.cells_per_attractor[static_cast<std::size_t>(a)]);
    std::cerr << fmt::format(
        "basins: {} of {} cells{}{}; {}/cells.csv\n", outcome.cells_done, outcome.cells_total,
        outcome.complete ? fmt::format(" ({}{}other: {})", counts, counts.empty() ? "" : ", ",
                                       outcome.cells_per_attractor.back())
                         : "",
        outcome.complete ? "" : " (incomplete: --resume continues)", o.out);
  }
  if (interruptSignal() != 0) return interruptExitCode();
  return kOk;
}

}  // namespace

Runner addBasinsCommand(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "basins",
      "Basins of attraction: a grid of initial states, each run to its attractor and classified "
      "by the periodic orbit it reaches; docs/periodic.md");
  auto o = std::make_shared<BasinsCliOptions>();
  o->source.addOptions(*cmd);
  cmd->add_option("--x-coordinate", o->b.x_coordinate, "Horizontal axis: q<i> or u<i> (0-based)")
      ->capture_default_str();
  cmd->add_option("--y-coordinate", o->b.y_coordinate, "Vertical axis: q<i> or u<i> (0-based)")
      ->capture_default_str();
  cmd->add_option("--x-range", o->x_range, "a,b")->capture_default_str();
  cmd->add_option("--y-range", o->y_range, "c,d")->capture_default_str();
  cmd->add_option("--resolution", o->resolution, "NX,NY cells")->capture_default_str();
  cmd->add_option("--transient-periods", o->b.transient_periods,
                  "Forcing periods run before a cell is classified")
      ->capture_default_str();
  cmd->add_option("--max-period", o->b.max_period,
                  "The longest period (in forcing periods) looked for")
      ->capture_default_str();
  cmd->add_option("--tolerance", o->b.tolerance,
                  "Section points closer than this (relative, inf-norm) are the same")
      ->capture_default_str();
  cmd->add_option(
      "--orbits", o->setup.orbits,
      "summary.json files of impactkit periodic (its orbit) or impactkit continue (its stable "
      "orbits at this system's value of the continued parameter, --value with --parameter): "
      "classify by these orbits (repeatable)");
  cmd->add_option("--parameter", o->setup.parameter,
                  "Set this system parameter (omega, amplitude, restitution[i], gap[i], damping) "
                  "to --value first");
  cmd->add_option("--value", o->setup.value, "The value of --parameter");
  cmd->add_option("--threads", o->b.threads, "Worker threads: 0 = one per hardware thread")
      ->capture_default_str();
  cmd->add_option("--out", o->out, "Output directory")->required();
  cmd->add_flag("--resume", o->b.resume, "Continue the grid in --out");
  cmd->add_flag("--quiet", o->quiet, "No progress on stderr");
  cmd->add_flag("--no-figure", o->no_figure, "Do not run gnuplot");
  return [o, cmd] {
    o->b.command_line = commandLine(*cmd, "impactkit basins", {"--resume"});
    return runBasinsCommand(*o);
  };
}

}  // namespace impactkit::cli
