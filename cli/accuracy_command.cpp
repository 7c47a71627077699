// impactkit accuracy: the work-precision study of the integrators against the exact flow
// (analysis/accuracy_study.hpp): accuracy.csv, accuracy.md, summary.json, accuracy.png/svg.

#include <fmt/format.h>

#include <chrono>
#include <cmath>
#include <iostream>
#include <memory>

#include "cli_support.hpp"
#include "commands.hpp"
#include "impactkit/analysis/accuracy_study.hpp"
#include "impactkit/analysis/atomic_file.hpp"
#include "impactkit/analysis/observer_result.hpp"
#include "run_options.hpp"

namespace impactkit::cli {
namespace {

struct AccuracyCliOptions {
  SystemSource source;
  double t_end = 0.0;
  int events = 25;
  std::string rtols = "1e-4,1e-6,1e-8,1e-10,1e-12";
  std::string steps = "1e-3,3e-4,1e-4";
  std::string times;
  double atol_factor = 1e-2;
  double threshold = 1e-3;
  double horizon_dt = 0.01;
  int repeats = 1;
  bool observe = false;
  bool quiet = false;
  bool no_figure = false;
  bool force = false;
  std::string out = "accuracy";
  std::string command_line;
};

/// "none" (empty) or a list of numbers; the study checks the values (accuracySweep,
/// validateAccuracyRequest: laws::InputError with the field, named by its flag).
std::vector<double> listOption(const std::string& text, const std::string& option) {
  if (text == "none") return {};
  const auto v = parseVector(text, option);
  return {v.data(), v.data() + v.size()};
}

int runAccuracy(const AccuracyCliOptions& o) {
  checkOutOption(o.out);
  analysis::AccuracyRequest rq;
  rq.t_end = o.t_end;
  rq.events = o.events;
  rq.horizon_dt = o.horizon_dt;
  rq.horizon_threshold = o.threshold;
  rq.repeats = o.repeats;
  rq.configurations =
      analysis::accuracySweep(listOption(o.rtols, "--rtols"), listOption(o.steps, "--steps"),
                              core::SimulationOptions{}, o.atol_factor);
  if (o.times.empty()) {
    // Default: the report times of summary.json within the horizon, and t_end.
    for (double t : analysis::reportTimes()) {
      if (t < o.t_end) rq.times.push_back(t);
    }
    rq.times.push_back(o.t_end);
  } else {
    rq.times = listOption(o.times, "--times");
  }
  // Before the system is loaded and the directory prepared: bad options change nothing.
  analysis::validateAccuracyRequest(rq);

  const auto system = o.source.load();
  const auto& d = system.description();
  if (!d.master) throw BadInput("the system has no master initial state (master.q0, master.u0)");
  if (o.observe && !d.slave)
    throw BadInput("--observe: the system has no slave initial state (slave.q0, slave.u0)");
  rq.master = *d.master;
  if (o.observe) rq.slave = *d.slave;
  // The study turns a configuration's failure into a row status; options no integrator can
  // honour (an rtol below the unit round-off, ...) are bad input instead, found before any run
  // (their SimulationOptions paths are named by the sweep's flags, cli/field_flags.cpp).
  for (const auto& c : rq.configurations) {
    core::validateSimulationOptions(c.options);
    core::SimulationOptions grid = c.options;
    grid.dt_output = o.horizon_dt;  // the horizon comparison's samples
    checkRunLimits(system, o.t_end, grid, true, o.observe, o.force);
  }
  const std::size_t total = rq.configurations.size() + 1;
  auto done = std::make_shared<std::size_t>(0);
  if (!o.quiet) {
    rq.on_row = [done, total](const analysis::AccuracyRow& r) {
      ++*done;
      if (r.status != "ok") {
        std::cerr << fmt::format("impactkit: [{}/{}] {}: {}\n", *done, total, r.label, r.status);
        return;
      }
      std::cerr << fmt::format(
          "impactkit: [{}/{}] {}: wall {:.4g} s, event-time error {:.3g}, state error {:.3g}, "
          "parts at {}\n",
          *done, total, r.label, r.wall_time_s, r.event_time_error, r.state_error,
          std::isnan(r.parts_at) ? std::string("never") : fmt::format("{:g} s", r.parts_at));
    };
  }
  // The study owns its directory: no file of an earlier study stays, also when this one fails.
  analysis::prepareOutputDirectory(o.out, analysis::accuracyStudyFiles());
  const auto start = std::chrono::steady_clock::now();
  const analysis::AccuracyResult result = analysis::runAccuracyStudy(system, rq);
  const double wall =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const std::string label = o.source.file.empty() ? o.source.example : o.source.file;
  analysis::writeAccuracyStudy(o.out, system, rq, result, label, o.command_line, wall,
                               !o.no_figure);
  // The study's result is its files; this summary is for a human: stderr.
  if (!o.quiet)
    std::cerr << fmt::format(
        "accuracy: {} configurations, horizon ({}) {}; wrote {}/accuracy.{{csv,md}}, "
        "summary.json\n",
        result.rows.size(), result.horizon_label.empty() ? "none" : result.horizon_label,
        std::isnan(result.horizon) ? fmt::format("beyond t_end = {} s", o.t_end)
                                   : fmt::format("{:g} s", result.horizon),
        o.out);
  return kOk;
}

}  // namespace

Runner addAccuracyCommand(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "accuracy",
      "Work-precision study: CVODE and the time stepper against the exact flow (event times, "
      "states, V, wall time)");
  auto o = std::make_shared<AccuracyCliOptions>();
  o->source.addOptions(*cmd);
  cmd->add_option("--t-end", o->t_end, "Simulated time horizon [s]")->required();
  cmd->add_option("--compare-events", o->events, "Compare the first N master events (event times)")
      ->capture_default_str();
  cmd->add_option("--rtols", o->rtols, "CVODE relative tolerances (list, or none)")
      ->capture_default_str();
  cmd->add_option("--atol-factor", o->atol_factor, "CVODE atol = rtol * this factor")
      ->capture_default_str();
  cmd->add_option("--steps", o->steps,
                  "Time-stepper steps h [s], each for v-preserving and moreau-jean (list, or none)")
      ->capture_default_str();
  cmd->add_option("--times", o->times,
                  "Times at which the states (and V) are compared (default: 1,2,5,... < t-end, and "
                  "t-end)");
  cmd->add_option("--threshold", o->threshold,
                  "A run has parted from the reference where |x - x_ref|_inf > threshold x state "
                  "scale; in (0, 1]")
      ->capture_default_str();
  cmd->add_option("--horizon-dt", o->horizon_dt, "Grid spacing of the horizon comparison [s]")
      ->capture_default_str();
  cmd->add_option("--repeats", o->repeats, "Repeat each master run, keep the smallest wall time")
      ->capture_default_str();
  cmd->add_flag("--observe", o->observe,
                "Also run the observer (master + slave) and compare V(t) at the times");
  cmd->add_option("--out", o->out, "Output directory")->capture_default_str();
  cmd->add_flag("--force", o->force,
                "Run although a configuration's estimated output or work exceeds the limits of "
                "docs/simulation.md");
  cmd->add_flag("--quiet", o->quiet, "No progress lines on stderr");
  cmd->add_flag("--no-figure", o->no_figure, "Do not run gnuplot");
  return [o, cmd] {
    o->command_line = commandLine(*cmd, "impactkit accuracy");
    return runAccuracy(*o);
  };
}

}  // namespace impactkit::cli
