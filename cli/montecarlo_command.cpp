// impactkit montecarlo: a study of attractive incremental stability over many slave initial
// conditions (analysis/monte_carlo.hpp).

#include <fmt/format.h>

#include <cmath>
#include <iostream>
#include <memory>
#include <sstream>

#include "cli_support.hpp"
#include "commands.hpp"
#include "impactkit/analysis/monte_carlo.hpp"
#include "impactkit/analysis/run_estimate.hpp"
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

std::vector<std::pair<double, double>> parseBox(const std::string& text) {
  std::vector<std::pair<double, double>> box;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    const auto colon = item.find(':');
    if (colon == std::string::npos) throw BadInput("--slave-box: '" + item + "' is not lo:hi");
    const auto lo = parseVector(item.substr(0, colon), "--slave-box");
    const auto hi = parseVector(item.substr(colon + 1), "--slave-box");
    box.emplace_back(lo(0), hi(0));
  }
  return box;
}

int runMonteCarloCommand(MonteCarloCliOptions& o) {
  // First: under mpirun, MPI_Init before anything else (and before the signal handlers below).
  const MpiSession mpi;
  o.run.check();
  const auto system = o.run.source.loadDescription();
  // Every trial is one observer run over t_end (the master's runs are shared).
  {
    const auto built = o.run.source.build(system);
    checkRunLimits(built, o.run.t_end, o.run.sim, true, true, o.run.force);
    // The study as a whole: trials x the work of a trial, and trials.jsonl.
    if (!o.run.force && o.trials >= 1) {
      analysis::checkStudyLimits(analysis::estimateRun(built, o.run.t_end, o.run.sim, true, true),
                                 o.trials, built.dofs());
    }
  }
  analysis::MonteCarloOptions mc;
  mc.trials = o.trials;
  mc.t_end = o.run.t_end;
  mc.seed = o.seed;
  mc.threads = o.threads;
  mc.simulation = o.run.sim;
  // The path (docs/montecarlo.md, "Two paths"): auto = the ensemble unless --integrator asks
  // for cvode or timestep, which then runs per trial (the independent cross-check). The
  // ensemble's master runs with --integrator if given, else exact.
  if (o.path == "auto") {
    mc.path = !o.integrator_given || o.run.sim.integrator.kind == core::IntegratorKind::Exact
                  ? analysis::MonteCarloPath::Ensemble
                  : analysis::MonteCarloPath::PerTrial;
  } else if (o.path == "ensemble") {
    mc.path = analysis::MonteCarloPath::Ensemble;
  } else if (o.path == "per-trial") {
    mc.path = analysis::MonteCarloPath::PerTrial;
  } else {
    throw BadInput("--path: '" + o.path + "' (expected auto, ensemble or per-trial)");
  }
  if (mc.path == analysis::MonteCarloPath::Ensemble && !o.integrator_given)
    mc.simulation.integrator.kind = core::IntegratorKind::Exact;
  mc.out = o.run.out_dir;
  mc.resume = o.resume;
  mc.pairs = o.pairs;
  mc.trials_per_master = o.trials_per_master;
  mc.sync_tolerance = o.sync_tolerance;
  mc.figure = !o.run.no_figure;
  mc.command_line = o.command_line;
  mc.distributor = mpi.distributor();
  if (!o.box.empty() && !o.gauss.empty())
    throw BadInput("--slave-box and --slave-gauss exclude each other");
  if (!o.box.empty()) mc.box = parseBox(o.box);
  if (!o.gauss.empty()) {
    const auto s = parseVector(o.gauss, "--slave-gauss");
    mc.sigma.assign(s.data(), s.data() + s.size());
  }
  if (mc.box.empty() && mc.sigma.empty()) {
    // Default: a box of +-1 around the center on every component.
    mc.box.assign(2 * static_cast<std::size_t>(system.dofs()), {-1.0, 1.0});
  }
  if (o.center != "slave" && o.center != "master")
    throw BadInput("--center: '" + o.center + "' (expected slave or master)");
  mc.center_on_master = o.center == "master";
  for (const auto& v : o.vary) mc.vary.push_back(analysis::parseParameterRange(v, system.dofs()));
  if (o.control == "none") {
    mc.control = analysis::NegativeControl::None;
  } else if (o.control == "newton-slave") {
    mc.control = analysis::NegativeControl::NewtonSlave;
  } else if (o.control.rfind("hold-closed:", 0) == 0) {
    mc.control = analysis::NegativeControl::HoldClosed;
    const auto v = parseVector(o.control.substr(12), "--control hold-closed");
    if (v.size() != 2 || v(0) < 0 || v(0) != std::floor(v(0))) {
      throw BadInput("--control: expected hold-closed:CONTACT,T (e.g. hold-closed:0,50)");
    }
    mc.hold_contact = static_cast<int>(v(0));
    mc.hold_from = v(1);
  } else {
    throw BadInput("--control: '" + o.control +
                   "' (expected none, newton-slave or hold-closed:CONTACT,T)");
  }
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
