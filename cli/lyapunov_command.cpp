// impactkit lyapunov: the master's Lyapunov spectrum through impacts (QR re-orthonormalisation of
// the tangent map, analysis/lyapunov_spectrum.hpp) and the observer's convergence exponent
// (analysis/observer_exponent.hpp); docs/tangent.md.

#include <fmt/format.h>

#include <cmath>
#include <iostream>
#include <memory>

#include "cli_support.hpp"
#include "commands.hpp"
#include "impactkit/analysis/lyapunov_study.hpp"
#include "impactkit/analysis/study_setup.hpp"
#include "interrupt.hpp"
#include "progress.hpp"
#include "run_options.hpp"

namespace impactkit::cli {
namespace {

struct LyapunovCliOptions {
  RunOptions run;
  analysis::LyapunovOptions spectrum;
  double transient = 0.0;
  int checkpoint_every = 0;
  bool observer = false;
  double observer_interval = 1.0;
  double observer_size = 1e-6;
  std::string montecarlo;
  bool resume = false;
  bool integrator_given = false;
  std::string command_line;
};

std::string exponentText(double x) {
  return std::isfinite(x) ? fmt::format("{:.6g}", x) : (std::isnan(x) ? "nan" : "-inf");
}

int runLyapunovCommand(LyapunovCliOptions& o) {
  // The exact tangent by default (--integrator cvode: the CVODE tangent, its cross-check).
  if (!o.integrator_given) o.run.integrator = "exact";
  o.run.check();
  const auto system = o.run.source.load();
  const auto& d = system.description();
  analysis::LyapunovStudyOptions so;
  so.spectrum = o.spectrum;
  so.spectrum.t_end = o.run.t_end;
  so.spectrum.transient = o.transient;
  so.tangent.simulation = o.run.sim;
  so.observer = o.observer;
  // The master's presence and the run limits (shared with Python).
  analysis::prepareLyapunovStudy(system, so, o.run.force);
  so.checkpoint_every = o.checkpoint_every;
  so.observer_options.interval = o.observer_interval;
  so.observer_options.size = o.observer_size;
  so.montecarlo = o.montecarlo;
  so.out = o.run.out_dir;
  so.resume = o.resume;
  so.figure = !o.run.no_figure;
  so.command_line = o.command_line;
  so.system_label = o.run.source.file.empty() ? o.run.source.example : o.run.source.file;
  so.stop = &installInterruptHandlers();
  analysis::LyapunovStudyOutcome outcome;
  setPhase("running the spectrum");
  {
    std::unique_ptr<Progress> progress =
        std::make_unique<Progress>("lyapunov", "intervals", o.run.quiet);
    so.on_phase = [&](const std::string& phase) {
      if (phase == "observer") {
        setPhase("running the observer's segments");
        progress.reset();  // ends the spectrum's bar
        progress = std::make_unique<Progress>("lyapunov --observer", "segments", o.run.quiet);
      }
    };
    // The sink of the current Progress (the observer's replaces the spectrum's).
    so.on_progress = [&](std::size_t done, std::size_t total) {
      if (progress) progress->update(done, total);
    };
    if (o.run.quiet) so.on_progress = nullptr;
    outcome = analysis::runLyapunovStudy(system, *d.master, so);
  }
  if (!outcome.complete) {
    if (!o.run.quiet) {
      std::cerr << fmt::format(
          "lyapunov: interrupted; {}/checkpoint.json keeps the last checkpoint (--resume "
          "continues)\n",
          o.run.out_dir);
    }
    return interruptSignal() != 0 ? interruptExitCode() : kNumericalFailure;
  }
  if (!o.run.quiet) {
    const auto& r = outcome.spectrum;
    std::string ex;
    for (Eigen::Index i = 0; i < r.exponents.size(); ++i) {
      if (i) ex += ", ";
      ex += exponentText(r.exponents(i));
      if (std::isfinite(r.uncertainty(i))) ex += fmt::format(" +- {:.2g}", r.uncertainty(i));
    }
    std::cerr << fmt::format(
        "lyapunov: exponents (1/s) {}; sum {}; Kaplan-Yorke {:.4g}; {} events, "
        "{} captures\n",
        ex, exponentText(r.sum), r.kaplan_yorke, r.events, r.captures);
    if (outcome.observer) {
      std::cerr << fmt::format(
          "lyapunov: observer error exponent {} +- {:.2g} 1/s (V decays at {} 1/s)\n",
          exponentText(outcome.observer->exponent), outcome.observer->uncertainty,
          exponentText(outcome.observer->V_decay_rate));
    }
    std::cerr << "lyapunov: wrote " << o.run.out_dir
              << "/{summary.json,running.csv,windows.csv,histogram.csv"
              << (o.run.no_figure ? "" : ",figure.png,figure.svg") << "}\n";
  }
  return kOk;
}

}  // namespace

Runner addLyapunovCommand(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "lyapunov",
      "Lyapunov spectrum of the master through impacts (QR re-orthonormalisation of the tangent "
      "map) and the observer's convergence exponent");
  auto o = std::make_shared<LyapunovCliOptions>();
  o->run.addOptions(*cmd);
  cmd->add_option("--transient", o->transient,
                  "Simulated time [s] before the exponents are summed (the basis aligns)")
      ->capture_default_str();
  cmd->add_option("--exponents", o->spectrum.exponents,
                  "How many exponents (the largest first): 1..2f; 0 = all 2f")
      ->capture_default_str();
  cmd->add_option("--renormalise", o->spectrum.renormalise,
                  "Re-orthonormalisation interval [s] (Householder QR)")
      ->capture_default_str();
  cmd->add_option("--windows", o->spectrum.windows,
                  "Independent windows for the uncertainty (standard error), >= 2")
      ->capture_default_str();
  cmd->add_option("--ft-intervals", o->spectrum.finite_time_intervals,
                  "Intervals per finite-time exponent of the histogram (blocks of "
                  "ft-intervals x renormalise seconds)")
      ->capture_default_str();
  cmd->add_option("--bins", o->spectrum.histogram_bins, "Bins of the finite-time histogram")
      ->capture_default_str();
  cmd->add_option("--capture-tol", o->spectrum.capture_rank_tolerance,
                  "After a capture, R_ii <= tol x max R_jj marks exponent i as -inf; in (0, 1)")
      ->capture_default_str();
  cmd->add_option("--checkpoint-every", o->checkpoint_every,
                  "Intervals between checkpoints (0: about 50 over the run)")
      ->capture_default_str();
  cmd->add_flag("--observer", o->observer,
                "Also the observer's convergence exponent (the slave-master error, renormalised)");
  cmd->add_option("--observer-interval", o->observer_interval,
                  "Renormalisation grid of the observer's error [s]")
      ->capture_default_str();
  cmd->add_option("--observer-size", o->observer_size,
                  "The error's size after renormalisation, relative to the master's state scale; "
                  "in (0, 1e-2]")
      ->capture_default_str();
  cmd->add_option("--montecarlo", o->montecarlo,
                  "A finished montecarlo study's directory: its rate quantiles go beside the "
                  "observer's exponent (with --observer)");
  cmd->add_flag("--resume", o->resume, "Continue the run in --out from its checkpoint.json");
  return [o, cmd] {
    o->command_line = commandLine(*cmd, "impactkit lyapunov", {"--resume"});
    o->integrator_given = cmd->count("--integrator") > 0;
    return runLyapunovCommand(*o);
  };
}

}  // namespace impactkit::cli
