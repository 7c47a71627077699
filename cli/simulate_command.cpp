// impactkit simulate: the master alone (geometric unilateral constraints), event-driven.

#include <memory>

#include "commands.hpp"
#include "interrupt.hpp"
#include "run_options.hpp"

namespace impactkit::cli {

Runner addSimulateCommand(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "simulate", "Simulate the master (geometric constraints, eqs. 8-9) event-driven with CVODE");
  auto o = std::make_shared<RunOptions>();
  o->addOptions(*cmd);
  return [o] {
    o->check();
    const auto system = o->source.load();
    if (!system.description().master) {
      throw BadInput("the system has no master initial state (master.q0, master.u0)");
    }
    o->checkLimits(system, true, false);
    analysis::RunRequest rq;
    rq.mode = analysis::RunMode::Simulate;
    rq.master = system.description().master;
    rq.t_end = o->t_end;
    rq.options = o->sim;
    rq.out_dir = o->out_dir;
    rq.system_label = o->source.file.empty() ? o->source.example : o->source.file;
    rq.figure = !o->no_figure;
    rq.progress = o->progress();
    return runInterruptibly(system, rq, *o);
  };
}

}  // namespace impactkit::cli
