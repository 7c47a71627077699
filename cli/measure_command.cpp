// impactkit measure: the event log an imperfect collision sensor reports (issue 17): a true log
// (--events FILE, or the master simulated from the system) corrupted by analysis::corruptEventLog,
// written as events.csv (readable by `observe --events`) with the ground truth and the per-entry
// record beside it (docs/robustness.md). The run is analysis::runMeasure (Python's too); this file
// parses flags and prints the summary line.

#include <iostream>
#include <memory>
#include <string>

#include "cli_support.hpp"
#include "commands.hpp"
#include "impactkit/analysis/measurement_run.hpp"

namespace impactkit::cli {

namespace {

struct MeasureOptions {
  SystemSource source;
  analysis::MeasureRequest rq;
  std::string events;
  double t_end = 0.0;
  std::string out;
  bool quiet = false;
  CLI::Option* t_end_option = nullptr;
};

int runMeasure(MeasureOptions& o) {
  if (o.out.empty()) throw BadInput("--out: empty path (an output file is required)");
  analysis::MeasureRequest& rq = o.rq;
  if (o.t_end_option != nullptr && o.t_end_option->count() > 0) rq.t_end = o.t_end;
  analysis::checkMeasureRequest(rq);
  if (!rq.t_end && o.events.empty())
    throw BadInput("--t-end: required without --events (the master's horizon)");
  rq.events_file = o.events;
  rq.out = o.out;
  rq.on_phase = [](const std::string& phase) { setPhase(phase); };
  const auto system = o.source.load();
  const analysis::MeasureOutcome outcome = analysis::runMeasure(system, rq);
  const analysis::CorruptedLog& c = outcome.corrupted;
  if (!o.quiet) {
    std::cerr << "impactkit measure: " << outcome.truth.size() << " true entries: " << c.kept
              << " kept, " << c.moved << " moved, " << c.swapped << " swapped, " << c.missed
              << " missed, " << c.dead_time << " in dead time, " << c.beyond_horizon
              << " beyond t_end; " << c.spurious << " spurious; " << c.measured.size()
              << " entries written to " << o.out << '\n';
  }
  return kOk;
}

}  // namespace

Runner addMeasureCommand(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "measure",
      "Corrupt an event log as an imperfect collision sensor would (jitter, latency, clock, "
      "misses, dead time, spurious detections, contact swaps); docs/robustness.md");
  auto o = std::make_shared<MeasureOptions>();
  o->source.addOptions(*cmd);
  cmd->add_option("--events", o->events,
                  "The true log (CSV t,contact,kind[,gamma_minus,gamma_plus]); without it the "
                  "master is simulated to --t-end");
  o->t_end_option =
      cmd->add_option("--t-end", o->t_end,
                      "Horizon [s]: the master's run, the spurious process and the record's end "
                      "(default with --events: the log's last event)");
  cmd->add_option("--integrator", o->rq.integrator, "The master's integrator: cvode | exact")
      ->capture_default_str();
  cmd->add_option("--jitter", o->rq.model.jitter,
                  "Timing jitter [s]: sigma (gaussian) or half-width (uniform)")
      ->capture_default_str();
  cmd->add_option("--jitter-kind", o->rq.jitter_kind, "gaussian | uniform")->capture_default_str();
  cmd->add_option("--latency", o->rq.model.latency, "Constant detection latency d [s]")
      ->capture_default_str();
  cmd->add_option("--clock", o->rq.model.clock,
                  "Sampler period H [s]: times reported at the next tick k H (0: off)")
      ->capture_default_str();
  cmd->add_option("--miss", o->rq.model.p_miss, "Probability that an impact is not detected")
      ->capture_default_str();
  cmd->add_option("--dead-time", o->rq.model.dead_time,
                  "Sensor dead time [s] after a detected impact (per contact)")
      ->capture_default_str();
  cmd->add_option("--false-rate", o->rq.model.false_rate,
                  "Rate of spurious impacts [1/s] (Poisson process)")
      ->capture_default_str();
  cmd->add_option("--false-contact", o->rq.model.false_contact,
                  "Contact of the spurious impacts (-1: uniformly random)")
      ->capture_default_str();
  cmd->add_option("--swap", o->rq.model.p_swap,
                  "Probability that an impact is reported on another contact (m >= 2)")
      ->capture_default_str();
  cmd->add_option("--seed", o->rq.seed, "Seed of the counter-based random numbers")
      ->capture_default_str();
  cmd->add_option("--out", o->out,
                  "The measured events.csv; the truth goes to <out>.truth.csv and the per-entry "
                  "record to <out>.record.csv (<out> without its .csv)")
      ->required();
  cmd->add_flag("--quiet", o->quiet, "No summary line on stderr");
  return [o] { return runMeasure(*o); };
}

}  // namespace impactkit::cli
