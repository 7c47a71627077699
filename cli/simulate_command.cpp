// impactkit simulate: the master alone (geometric unilateral constraints), event-driven.

#include <memory>

#include "commands.hpp"
#include "impactkit/analysis/run_setup.hpp"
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
    analysis::RunRequest rq = analysis::simulateRequest(system, o->t_end, o->sim);
    o->checkLimits(system, true, false);
    rq.out_dir = o->out_dir;
    rq.system_label = o->source.file.empty() ? o->source.example : o->source.file;
    rq.figure = !o->no_figure;
    rq.progress = o->progress();
    return runInterruptibly(system, rq, *o);
  };
}

}  // namespace impactkit::cli
