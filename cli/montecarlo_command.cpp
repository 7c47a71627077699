// impactkit montecarlo: a study of attractive incremental stability over many slave initial
// conditions (analysis/monte_carlo.hpp).

#include <fmt/format.h>

#include <cmath>
#include <iostream>
#include <memory>

#include "cli_support.hpp"
#include "commands.hpp"
#include "impactkit/analysis/monte_carlo.hpp"
#include "impactkit/analysis/study_setup.hpp"
#include "impactkit/core/model/validation.hpp"
#include "interrupt.hpp"
#include "progress.hpp"
#include "run_options.hpp"
#include "study_mpi.hpp"

namespace impactkit::cli {
namespace {

struct MonteCarloCliOptions {
  RunOptions run;
  int trials = 100;
  std::uint64_t seed = 1;
  int threads = 0;
  std::string box, gauss, center = "slave", control = "none";
  std::vector<std::string> vary;
  int trials_per_master = 0;
  int pairs = 0;
  double sync_tolerance = 1e-6;
  bool resume = false;
  std::string path = "auto";
  bool integrator_given = false;  // --integrator on the command line
  std::string command_line;
};

int runMonteCarloCommand(MonteCarloCliOptions& o) {
  // First: under mpirun, MPI_Init before anything else (and before the signal handlers below).
  const MpiSession mpi;
  o.run.check();
  const auto system = o.run.source.loadDescription();
  analysis::MonteCarloOptions mc;
  mc.trials = o.trials;
  mc.t_end = o.run.t_end;
  mc.seed = o.seed;
  mc.threads = o.threads;
  mc.simulation = o.run.sim;
  analysis::checkMonteCarloLimits(o.run.source.build(system), mc, o.run.force);
  mc.out = o.run.out_dir;
  mc.resume = o.resume;
  mc.pairs = o.pairs;
  mc.trials_per_master = o.trials_per_master;
  mc.sync_tolerance = o.sync_tolerance;
  mc.figure = !o.run.no_figure;
  mc.command_line = o.command_line;
  mc.distributor = mpi.distributor();
  // The path, the draws, the varied parameters and the control: shared with the Python module.
  analysis::MonteCarloSetup setup;
  setup.path = o.path;
  setup.integrator_given = o.integrator_given;
  if (!o.box.empty()) setup.box = parseBox(o.box, "--slave-box");
  if (!o.gauss.empty()) {
    const auto s = parseVector(o.gauss, "--slave-gauss");
    setup.sigma.assign(s.data(), s.data() + s.size());
  }
  setup.center = o.center;
  setup.vary = o.vary;
  setup.control = o.control;
  analysis::applyMonteCarloSetup(setup, system, mc);
  // SIGINT/SIGTERM: the study stops taking new trials and keeps every finished one.
  mc.stop = &installInterruptHandlers();
  analysis::MonteCarloOutcome outcome;
  setPhase("running the study");
  {
    Progress progress("montecarlo", "trials", o.run.quiet || mpi.rank() != 0);
    mc.on_progress = progress.sink();
    outcome = analysis::runMonteCarlo(system, mc);
  }
  // The study's result is its files; this summary is for a human: stderr (docs/simulation.md,
  // "Output streams").
  if (mpi.rank() == 0 && !o.run.quiet) {  // the other ranks' outcome is rank 0's
    std::cerr << fmt::format(
        "montecarlo: {} trials, {:.4f} synchronised{}{}\n", outcome.trials_done,
        outcome.fraction_synchronized,
        outcome.trials_failed ? fmt::format(", {} failed", outcome.trials_failed) : "",
        outcome.complete ? "" : " (incomplete: --resume continues)");
  }
  if (interruptSignal() != 0) return interruptExitCode();
  return kOk;
}

}  // namespace

Runner addMonteCarloCommand(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "montecarlo", "Monte-Carlo study of attractive incremental stability (Theorem 1)");
  auto o = std::make_shared<MonteCarloCliOptions>();
  o->run.addOptions(*cmd);
  cmd->add_option("--trials", o->trials, "Number of slave trials (>= 1)")->capture_default_str();
  cmd->add_option("--seed", o->seed, "Seed: trial i's random stream depends only on (seed, i)")
      ->capture_default_str();
  cmd->add_option("--threads", o->threads,
                  "Worker threads: 0 = one per hardware thread, or 1..4 x the hardware threads")
      ->capture_default_str();
  cmd->add_option("--slave-box", o->box,
                  "Slave initial state = center + uniform offsets lo:hi,... (2f intervals, q then "
                  "u; default -1:1 each)");
  cmd->add_option("--slave-gauss", o->gauss,
                  "Slave initial state = center + N(0, sigma^2) offsets sigma,... (2f values)");
  cmd->add_option("--center", o->center, "Center of the slave draws: slave | master")
      ->capture_default_str();
  cmd->add_option("--vary", o->vary,
                  "Master parameter KEY=lo:hi, drawn per master (restitution, forcing_amplitude, "
                  "forcing_omega, "
                  "damping_scale, master.q0.I, master.u0.I); repeatable");
  cmd->add_option("--trials-per-master", o->trials_per_master,
                  "Consecutive trials sharing one master run (0: all without --vary, 1 with it)")
      ->capture_default_str();
  cmd->add_option("--pairs", o->pairs, "Also follow this many pairs of slaves under the same chi")
      ->capture_default_str();
  cmd->add_option("--sync-tol", o->sync_tolerance,
                  "Synchronised once V <= tol * V0 to the end; tol in (0, 1e-2]")
      ->capture_default_str();
  cmd->add_option("--control", o->control,
                  "Negative control: none | newton-slave | hold-closed:CONTACT,T")
      ->capture_default_str();
  cmd->add_option("--path", o->path,
                  "How slaves are integrated: auto (the ensemble, unless --integrator is cvode "
                  "or timestep) | ensemble (one plan per master, trials in column blocks) | "
                  "per-trial (one simulation per trial)")
      ->capture_default_str();
  cmd->add_flag("--resume", o->resume,
                "Continue the study in --out: run only the trials missing from trials.jsonl");
  return [o, cmd] {
    // A command line that reruns the study (reports, summary.json): every option given,
    // shell-quoted; not --resume, which is how this run went, not what the study is.
    o->command_line = commandLine(*cmd, "impactkit montecarlo", {"--resume"});
    o->integrator_given = cmd->count("--integrator") > 0;
    return runMonteCarloCommand(*o);
  };
}

}  // namespace impactkit::cli
