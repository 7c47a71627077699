// impactkit robustness: the noise-level study of the observer (issue 17,
// analysis/robustness_study.hpp, docs/robustness.md "The noise-level study").

#include <fmt/format.h>

#include <iostream>
#include <memory>

#include "cli_support.hpp"
#include "commands.hpp"
#include "impactkit/analysis/robustness_study.hpp"
#include "impactkit/analysis/run_setup.hpp"
#include "impactkit/analysis/study_setup.hpp"
#include "interrupt.hpp"
#include "progress.hpp"
#include "run_options.hpp"
#include "study_mpi.hpp"

namespace impactkit::cli {
namespace {

struct RobustnessCliOptions {
  RunOptions run;
  int trials = 10;
  std::uint64_t seed = 1;
  int threads = 0;
  std::map<std::string, std::string> levels;  // kind -> "L1,L2,..."
  std::string gating = "none,window";
  bool integrator_given = false;
  analysis::GateSettings gate;  // --gating-window, ... --gating-sync-v (as observe's)
  std::string box;
  double tail = 1.0 / 3.0, v_sync = 1e-6;
  bool resume = false;
  std::string command_line;
};

int runRobustnessCommand(RobustnessCliOptions& o) {
  // First: under mpirun, MPI_Init before anything else (and before the signal handlers below).
  const MpiSession mpi;
  o.run.check();
  const auto system = o.run.source.loadDescription();
  analysis::RobustnessOptions ro;
  for (const auto& kind : analysis::robustnessKinds()) {
    const auto it = o.levels.find(kind);
    if (it == o.levels.end()) continue;
    const auto v = parseVector(it->second, "--" + kind);
    ro.noise.push_back({kind, std::vector<double>(v.data(), v.data() + v.size())});
  }
  // The gate's settings; its kind is each sub-study's (applyRobustnessSetup, --gating).
  ro.gate = analysis::gatingOptions(core::GatingKind::None, o.gate);
  ro.trials = o.trials;
  ro.t_end = o.run.t_end;
  ro.seed = o.seed;
  ro.threads = o.threads;
  ro.tail_fraction = o.tail;
  ro.v_sync = o.v_sync;
  ro.simulation = o.run.sim;
  ro.box = parseBox(o.box, "--slave-box");
  // The gates, the integrator (exact unless --integrator), the default box: shared with Python.
  analysis::applyRobustnessSetup({{o.gating}, o.integrator_given}, system, ro);
  ro.figure = !o.run.no_figure;
  ro.resume = o.resume;
  ro.out = o.run.out_dir;
  ro.command_line = o.command_line;
  ro.distributor = mpi.distributor();
  analysis::checkRobustnessLimits(o.run.source.build(system), ro, o.run.force);
  ro.stop = &installInterruptHandlers();
  analysis::RobustnessOutcome outcome;
  setPhase("running the study");
  {
    Progress progress("robustness", "trials", o.run.quiet || mpi.rank() != 0);
    ro.on_progress = progress.sink();
    outcome = analysis::runRobustnessStudy(system, ro);
  }
  if (mpi.rank() == 0 && !o.run.quiet) {  // the other ranks' outcome is rank 0's
    std::cerr << fmt::format(
        "robustness: {} trials{}{}\n", outcome.trials_done,
        outcome.trials_failed ? fmt::format(", {} failed", outcome.trials_failed) : "",
        outcome.complete ? "" : " (incomplete: --resume continues)");
  }
  if (interruptSignal() != 0) return interruptExitCode();
  return kOk;
}

}  // namespace

Runner addRobustnessCommand(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "robustness", "The observer under noisy collision times: a study over noise levels");
  auto o = std::make_shared<RobustnessCliOptions>();
  o->run.addOptions(*cmd);
  for (const auto& kind : analysis::robustnessKinds()) {
    cmd->add_option_function<std::string>(
        "--" + kind, [o, kind](const std::string& v) { o->levels[kind] = v; },
        fmt::format("Levels of {} L1,L2,... (each a sub-study; 0: the noiseless log)",
                    kind == "jitter"       ? "Gaussian timing jitter sigma [s]"
                    : kind == "miss"       ? "the miss probability p_miss"
                    : kind == "false-rate" ? "the spurious-impact rate [1/s]"
                    : kind == "latency"    ? "the detection latency [s]"
                    : kind == "dead-time"  ? "the sensor dead time [s]"
                    : kind == "clock"      ? "the sampler's clock period H [s]"
                    : kind == "latency-known"
                        ? "a detection latency [s] the slave compensates (--latency-compensation)"
                        : "the contact-swap probability"));
  }
  cmd->add_option("--gating", o->gating, "Gates, each a sub-study: none | window | none,window")
      ->capture_default_str();
  cmd->add_option("--gating-window", o->gate.window, "Window gate ratio W (> 0)")
      ->capture_default_str();
  cmd->add_option("--gating-floor", o->gate.floor, "Window gate floor F (>= 0, gap units)")
      ->capture_default_str();
  cmd->add_option("--gating-memory", o->gate.memory, "Window gate memory N (>= 1)")
      ->capture_default_str();
  cmd->add_option("--gating-reopen", o->gate.reopen,
                  "Consecutive rejections after which the gate warms up again (>= 0; 0: never)")
      ->capture_default_str();
  cmd->add_option("--gating-move", o->gate.move,
                  "on | off: the window gate moves accepted impacts to the slave's own crossing")
      ->capture_default_str();
  cmd->add_option("--gating-fill", o->gate.fill,
                  "on | off: the window gate fills in crossings the sensor did not report")
      ->capture_default_str();
  cmd->add_option("--gating-sync-v", o->gate.sync_v,
                  "V_hat at or below which moves and fills act (>= 0)")
      ->capture_default_str();
  cmd->add_option("--trials", o->trials, "Trials per level and gate (>= 1)")->capture_default_str();
  cmd->add_option("--seed", o->seed,
                  "Seed: trial i's slave state and noise depend only on (seed, i)")
      ->capture_default_str();
  cmd->add_option("--threads", o->threads,
                  "Worker threads: 0 = one per hardware thread, or 1..4 x the hardware threads")
      ->capture_default_str();
  cmd->add_option("--slave-box", o->box,
                  "Slave initial state = slave + uniform offsets lo:hi,... (2f intervals, q then "
                  "u; default -1:1 each)");
  cmd->add_option("--tail", o->tail,
                  "The V floor: median of V over the last fraction f of the run, f in (0, 1]")
      ->capture_default_str();
  cmd->add_option("--v-sync", o->v_sync, "Reached: V <= this from some time to the end (> 0)")
      ->capture_default_str();
  cmd->add_flag("--resume", o->resume,
                "Continue the study in --out: run only the trials missing from trials.jsonl");
  return [o, cmd] {
    o->command_line = commandLine(*cmd, "impactkit robustness", {"--resume"});
    o->integrator_given = cmd->count("--integrator") > 0;
    return runRobustnessCommand(*o);
  };
}

}  // namespace impactkit::cli
