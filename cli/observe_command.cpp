// impactkit observe: the observer of Section 7, a slave with switched kinematic constraints
// driven only by the master's collision times (or by a given event log).

#include <memory>

#include "commands.hpp"
#include "impactkit/analysis/run_setup.hpp"
#include "impactkit/core/engine/slave_simulation.hpp"
#include "impactkit/core/model/validation.hpp"
#include "interrupt.hpp"
#include "run_options.hpp"

namespace impactkit::cli {

namespace {

struct ObserveOptions {
  RunOptions run;
  std::string events;
  std::string slave_q0, slave_u0;
  std::string slave_law;
  double latency_compensation = 0.0;
  std::string gating = "none";
  analysis::GateSettings gate;  // --gating-window, ... --gating-sync-v
};

int runObserve(ObserveOptions& o) {
  o.run.check();
  const auto system = o.run.source.load();
  analysis::ObserveSetup setup;
  if (!o.slave_law.empty())
    setup.slave_law = laws::impactLawKindFromString(o.slave_law, "slave_options.law");
  setup.gating = analysis::gatingOptions(core::gatingKindFromString(o.gating), o.gate);
  setup.latency_compensation = o.latency_compensation;
  if (!o.slave_q0.empty()) setup.slave_q0 = parseVector(o.slave_q0, "--slave-q0");
  if (!o.slave_u0.empty()) setup.slave_u0 = parseVector(o.slave_u0, "--slave-u0");
  if (!o.events.empty()) {
    try {
      setup.events = core::EventLog::readCsvFile(o.events, system.contacts());
    } catch (const core::EventLogError& e) {
      throw BadInput(std::string("--events: ") + e.what());
    }
  }
  // The checks and the request are the library's (analysis/run_setup.hpp), as in Python.
  analysis::RunRequest rq = analysis::observeRequest(system, setup, o.run.t_end, o.run.sim);
  o.run.checkLimits(system, rq.mode != analysis::RunMode::ObserveLog, true);
  rq.out_dir = o.run.out_dir;
  rq.system_label = o.run.source.file.empty() ? o.run.source.example : o.run.source.file;
  rq.figure = !o.run.no_figure;
  rq.progress = o.run.progress();
  return runInterruptibly(system, rq, o.run);
}

}  // namespace

Runner addObserveCommand(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "observe",
      "Run the collision-time observer (Section 7): master and slave, V(t) of eq. 47, figure");
  auto o = std::make_shared<ObserveOptions>();
  o->run.addOptions(*cmd);
  cmd->add_option("--events", o->events,
                  "Drive the slave by this event log (CSV t,contact,kind) instead of a master run");
  cmd->add_option("--slave-q0", o->slave_q0,
                  "Slave initial positions q1,q2,... (default: the system's)");
  cmd->add_option("--slave-u0", o->slave_u0,
                  "Slave initial velocities u1,u2,... (default: the system's)");
  cmd->add_option(
      "--slave-law", o->slave_law,
      "Slave impact law: poisson | newton (default: the system's; newton is the negative control)");
  cmd->add_option("--latency-compensation", o->latency_compensation,
                  "With --events: apply each logged event at t - D (a known sensor latency D; "
                  "instants before 0 at 0)");
  cmd->add_option("--gating", o->gating,
                  "none (the paper's observer, default) | window: apply a logged impact only if "
                  "the slave's own gap is within the window (docs/robustness.md)");
  cmd->add_option("--gating-window", o->gate.window,
                  "Window ratio W: |g_s,i| <= W sqrt(2 c_i V_hat) + floor (default 10)");
  cmd->add_option("--gating-floor", o->gate.floor,
                  "Absolute part of the window, in the gap's units (default 0)");
  cmd->add_option(
      "--gating-memory", o->gate.memory,
      "Applied impacts in the residual estimate V_hat, and of the warm-up (default 16)");
  cmd->add_option("--gating-reopen", o->gate.reopen,
                  "Consecutive rejected impacts after which the gate forgets V_hat and warms up "
                  "again (default 2; 0: never)");
  cmd->add_option("--gating-move", o->gate.move,
                  "on | off (default): with --gating window and --events, apply an accepted impact "
                  "at the slave's own gap crossing within the window (docs/robustness.md)");
  cmd->add_option("--gating-fill", o->gate.fill,
                  "on | off (default): with --gating window and --events, apply the slave's own "
                  "impact at a gap crossing the sensor did not report within the window");
  cmd->add_option("--gating-sync-v", o->gate.sync_v,
                  "V_hat at or below which moves and fills act (the slave counts itself "
                  "synchronised; default 1e-6)");
  return [o] { return runObserve(*o); };
}

}  // namespace impactkit::cli
