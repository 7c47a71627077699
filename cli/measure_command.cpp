// impactkit measure: the event log an imperfect collision sensor reports (issue 17): a true log
// (--events FILE, or the master simulated from the system) corrupted by analysis::corruptEventLog,
// written as events.csv (readable by `observe --events`) with the ground truth and the per-entry
// record beside it (docs/robustness.md).

#include <cmath>
#include <filesystem>
#include <iostream>
#include <limits>
#include <memory>
#include <utility>
#include <vector>

#include "cli_support.hpp"
#include "commands.hpp"
#include "impactkit/analysis/atomic_file.hpp"
#include "impactkit/analysis/measurement_model.hpp"
#include "impactkit/core/engine/master_simulation.hpp"

namespace impactkit::cli {

namespace {

struct MeasureOptions {
  SystemSource source;
  std::string events;
  double t_end = 0.0;
  std::string integrator = "cvode";
  analysis::MeasurementModel model;
  std::string jitter_kind = "gaussian";
  std::uint64_t seed = 1;
  std::string out;
  bool quiet = false;
  CLI::Option* t_end_option = nullptr;
};

/// `out` with its ".csv" replaced by `suffix` (appended when it has none).
std::filesystem::path besideOut(const std::string& out, const std::string& suffix) {
  std::string base = out;
  if (base.size() >= 4 && base.compare(base.size() - 4, 4, ".csv") == 0)
    base.erase(base.size() - 4);
  return base + suffix;
}

int runMeasure(MeasureOptions& o) {
  if (o.out.empty()) throw BadInput("--out: empty path (an output file is required)");
  o.model.jitter_kind = analysis::jitterKindFromString(o.jitter_kind);
  const bool t_end_given = o.t_end_option != nullptr && o.t_end_option->count() > 0;
  if (t_end_given && (!std::isfinite(o.t_end) || !(o.t_end > 0.0)))
    throw BadInput("--t-end: must be a finite number > 0");
  const auto system = o.source.load();
  analysis::validateMeasurementModel(o.model, system.contacts());
  setPhase("reading or simulating the true log");
  core::EventLog truth;
  double t_end = o.t_end;
  if (!o.events.empty()) {
    try {
      truth = core::EventLog::readCsvFile(o.events, system.contacts());
    } catch (const core::EventLogError& e) {
      throw BadInput(std::string("--events: ") + e.what());
    }
    if (!t_end_given) {
      t_end = truth.empty() ? 0.0 : truth.events().back().t;
      if (!(t_end > 0.0)) throw BadInput("--t-end: required when the log has no event after t = 0");
    }
  } else {
    if (!t_end_given) throw BadInput("--t-end: required without --events (the master's horizon)");
    if (!system.description().master)
      throw BadInput(
          "the system has no master initial state (master.q0, master.u0); give --events FILE");
    core::SimulationOptions sim;
    sim.integrator.kind = core::integratorKindFromString(o.integrator, "integrator.kind");
    if (sim.integrator.kind == core::IntegratorKind::TimeStep)
      throw BadInput("--integrator: timestep is not event-driven (use cvode or exact)");
    sim.dt_output = t_end;  // only the log is used
    truth = core::simulateMaster(system, *system.description().master, t_end, sim).log;
  }
  setPhase("corrupting the log");
  analysis::CorruptedLog corrupted;
  corrupted = analysis::corruptEventLog(truth, o.model, o.seed, t_end);
  setPhase("writing");
  analysis::writeFileAtomically(besideOut(o.out, ".truth.csv"), truth.toCsv());
  analysis::writeFileAtomically(besideOut(o.out, ".record.csv"), analysis::recordCsv(corrupted));
  analysis::writeFileAtomically(o.out, corrupted.measured.toCsv());
  if (!o.quiet) {
    std::cerr << "impactkit measure: " << truth.size() << " true entries: " << corrupted.kept
              << " kept, " << corrupted.moved << " moved, " << corrupted.swapped << " swapped, "
              << corrupted.missed << " missed, " << corrupted.dead_time << " in dead time, "
              << corrupted.beyond_horizon << " beyond t_end; " << corrupted.spurious
              << " spurious; " << corrupted.measured.size() << " entries written to " << o.out
              << '\n';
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
  cmd->add_option("--integrator", o->integrator, "The master's integrator: cvode | exact")
      ->capture_default_str();
  cmd->add_option("--jitter", o->model.jitter,
                  "Timing jitter [s]: sigma (gaussian) or half-width (uniform)")
      ->capture_default_str();
  cmd->add_option("--jitter-kind", o->jitter_kind, "gaussian | uniform")->capture_default_str();
  cmd->add_option("--latency", o->model.latency, "Constant detection latency d [s]")
      ->capture_default_str();
  cmd->add_option("--clock", o->model.clock,
                  "Sampler period H [s]: times reported at the next tick k H (0: off)")
      ->capture_default_str();
  cmd->add_option("--miss", o->model.p_miss, "Probability that an impact is not detected")
      ->capture_default_str();
  cmd->add_option("--dead-time", o->model.dead_time,
                  "Sensor dead time [s] after a detected impact (per contact)")
      ->capture_default_str();
  cmd->add_option("--false-rate", o->model.false_rate,
                  "Rate of spurious impacts [1/s] (Poisson process)")
      ->capture_default_str();
  cmd->add_option("--false-contact", o->model.false_contact,
                  "Contact of the spurious impacts (-1: uniformly random)")
      ->capture_default_str();
  cmd->add_option("--swap", o->model.p_swap,
                  "Probability that an impact is reported on another contact (m >= 2)")
      ->capture_default_str();
  cmd->add_option("--seed", o->seed, "Seed of the counter-based random numbers")
      ->capture_default_str();
  cmd->add_option("--out", o->out,
                  "The measured events.csv; the truth goes to <out>.truth.csv and the per-entry "
                  "record to <out>.record.csv (<out> without its .csv)")
      ->required();
  cmd->add_flag("--quiet", o->quiet, "No summary line on stderr");
  return [o] { return runMeasure(*o); };
}

}  // namespace impactkit::cli
