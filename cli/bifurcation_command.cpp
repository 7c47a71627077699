// impactkit bifurcation: the brute-force bifurcation diagram, a parameter swept with each run
// starting from the last state (analysis/bifurcation_diagram.hpp, docs/periodic.md).

#include <fmt/format.h>

#include <iostream>
#include <memory>

#include "cli_support.hpp"
#include "commands.hpp"
#include "impactkit/analysis/bifurcation_diagram.hpp"
#include "impactkit/analysis/study_setup.hpp"
#include "interrupt.hpp"
#include "progress.hpp"
#include "study_mpi.hpp"

namespace impactkit::cli {
namespace {

struct BifurcationCliOptions {
  SystemSource source;
  analysis::BifurcationOptions b;
  analysis::BifurcationSetup setup;  // --section, --direction, --integrator
  std::string out;
  bool quiet = false;
  bool no_figure = false;
};

int runBifurcation(BifurcationCliOptions& o) {
  // First: under mpirun, MPI_Init before anything else (and before the signal handlers below).
  const MpiSession mpi;
  checkOutOption(o.out);
  analysis::applyBifurcationSetup(o.setup, o.b);  // shared with the Python module
  o.b.out = o.out;
  o.b.figure = !o.no_figure;
  o.b.distributor = mpi.distributor();
  setPhase("loading the system");
  const auto system = o.source.loadDescription();
  (void)o.source.build(system);
  o.b.stop = &installInterruptHandlers();
  setPhase("sweeping");
  analysis::BifurcationOutcome outcome;
  {
    Progress progress("bifurcation", "values", o.quiet || mpi.rank() != 0);
    o.b.on_progress = progress.sink();
    outcome = analysis::runBifurcationDiagram(system, o.b);
  }
  if (mpi.rank() == 0 && !o.quiet)  // the other ranks' outcome is rank 0's
    std::cerr << fmt::format("bifurcation: {} of {} values{}{}; {}/samples.csv{}\n",
                             outcome.values_done, outcome.values_total,
                             outcome.values_failed
                                 ? fmt::format(", {} failed (summary.json)", outcome.values_failed)
                                 : "",
                             outcome.complete ? "" : " (incomplete: --resume continues)", o.out,
                             outcome.complete && !o.no_figure ? ", diagram.png" : "");
  if (interruptSignal() != 0) return interruptExitCode();
  return kOk;
}

}  // namespace

Runner addBifurcationCommand(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "bifurcation",
      "Brute-force bifurcation diagram: sweep a parameter (each run starting from the last "
      "state), record section points after a transient; docs/periodic.md");
  auto o = std::make_shared<BifurcationCliOptions>();
  o->source.addOptions(*cmd);
  cmd->add_option("--parameter", o->b.parameter,
                  "The parameter swept: omega, amplitude, restitution, restitution[i], gap[i], "
                  "damping")
      ->required();
  cmd->add_option("--from", o->b.from, "First parameter value")->required();
  cmd->add_option("--to", o->b.to, "Last parameter value")->required();
  cmd->add_option("--values", o->b.values, "Number of parameter values (evenly spaced)")
      ->required();
  cmd->add_option("--transient-periods", o->b.transient_periods,
                  "Forcing periods run at each value before sampling")
      ->capture_default_str();
  cmd->add_option("--sample-periods", o->b.sample_periods,
                  "Forcing periods sampled at each value after the transient")
      ->capture_default_str();
  cmd->add_option("--section", o->setup.section,
                  "strobe (t = 0 mod T) | impact[i] (the impacts of contact i)")
      ->capture_default_str();
  cmd->add_option("--direction", o->setup.direction,
                  "up (--from to --to) | down (--to to --from) | both")
      ->capture_default_str();
  cmd->add_option("--blocks", o->b.blocks,
                  "Split each direction into this many chains, each starting from the initial "
                  "state (parallel work; part of the study, unlike --threads)")
      ->capture_default_str();
  cmd->add_option("--coordinate", o->b.coordinate,
                  "The figure's vertical axis: q<i>, u<i>, phase, gamma (default q0 on the strobe, "
                  "gamma on an impact section)");
  cmd->add_option("--threads", o->b.threads,
                  "Worker threads (chains run in parallel): 0 = one per hardware thread")
      ->capture_default_str();
  cmd->add_option("--integrator", o->setup.integrator, "exact | cvode")->capture_default_str();
  cmd->add_option("--distinct-tol", o->b.distinct_tolerance,
                  "Section points of one value closer than this (relative) count as one")
      ->capture_default_str();
  cmd->add_option("--overlay", o->b.overlay,
                  "A branches.csv of impactkit continue, drawn over the samples");
  cmd->add_option("--out", o->out, "Output directory")->required();
  cmd->add_flag("--resume", o->b.resume, "Continue the sweep in --out");
  cmd->add_flag("--quiet", o->quiet, "No progress on stderr");
  cmd->add_flag("--no-figure", o->no_figure, "Do not run gnuplot");
  return [o, cmd] {
    o->b.command_line = commandLine(*cmd, "impactkit bifurcation", {"--resume"});
    return runBifurcation(*o);
  };
}

}  // namespace impactkit::cli
