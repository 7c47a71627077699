// impactkit periodic: a periodic orbit of the stroboscopic map P_k by Newton shooting through
// the impacts (analysis/periodic_orbit.hpp, docs/periodic.md): summary.json, orbit.csv,
// orbit_events.csv and the phase portrait orbit.png / orbit.svg.

#include <fmt/format.h>
#include <cmath>
#include <iostream>
#include <memory>
#include <string>

#include "cli_support.hpp"
#include "commands.hpp"
#include "impactkit/analysis/atomic_file.hpp"
#include "impactkit/analysis/periodic_orbit.hpp"
#include "impactkit/analysis/periodic_report.hpp"
#include "impactkit/analysis/study_setup.hpp"
#include "interrupt.hpp"

namespace impactkit::cli {

namespace {

struct PeriodicCliOptions {
  SystemSource source;
  analysis::PeriodicOrbitOptions orbit;
  std::string x0;
  double from_run = -1.0;  // < 0: the default transient
  int transient_periods = 100;
  std::string out;
  bool quiet = false;
  bool no_figure = false;
  std::string command_line;
};

int runPeriodic(PeriodicCliOptions& o) {
  checkOutOption(o.out);
  o.orbit.map.tangent.grazing_tolerance = o.orbit.grazing_velocity_tolerance;
  analysis::validatePeriodicOrbitOptions(o.orbit);
  setPhase("loading the system");
  const auto system = o.source.load();
  const analysis::StroboscopicMap map(system, o.orbit.map);
  // The guess: --x0, or the master after a transient (shared with continue and Python).
  analysis::PeriodicGuessSetup guess_setup;
  if (!o.x0.empty()) guess_setup.x0 = parseVector(o.x0, "--x0");
  guess_setup.from_run = o.from_run;
  guess_setup.transient_periods = o.transient_periods;
  setPhase("running the transient");
  const analysis::PeriodicGuess initial =
      analysis::periodicInitialGuess(map, system.description(), guess_setup);
  const Eigen::VectorXd& guess = initial.x;
  const std::string& guess_source = initial.source;
  analysis::prepareOutputDirectory(o.out, analysis::periodicOutputFiles());
  const std::atomic<bool>& interrupted = installInterruptHandlers();
  const bool quiet = o.quiet;
  o.orbit.on_iterate = [&interrupted, quiet](const analysis::NewtonIterate& it) {
    if (!quiet)
      std::cerr << fmt::format("periodic: iteration {}: |F| = {:.3e}, |dx| = {:.3e}, lambda = {}\n",
                               it.iteration, it.residual, it.step, it.lambda);
    return !interrupted.load();
  };
  setPhase("shooting");
  analysis::PeriodicOrbit orbit;
  try {
    orbit = analysis::findPeriodicOrbit(map, guess, o.orbit);
  } catch (const analysis::PeriodicOrbitError& e) {
    if (e.reason() != analysis::PeriodicFailure::Interrupted) throw;
    std::cerr << "impactkit periodic: interrupted (" << e.what() << ")\n";
    return interruptExitCode();
  }
  setPhase("writing");
  analysis::writePeriodicOutputs(o.out, system, orbit, o.orbit, guess, guess_source, o.command_line,
                                 !o.no_figure);
  if (!o.quiet) {
    std::string mus;
    for (const auto& mu : orbit.multipliers)
      mus += fmt::format("{}{:.6g}{:+.6g}i (|mu| = {:.6g})", mus.empty() ? "" : ", ", mu.mu.real(),
                         mu.mu.imag(), mu.modulus);
    std::cerr << fmt::format(
        "periodic: period-{} orbit ({}), {} events per period, residual {:.2e} after {} "
        "iterations; multipliers {}; wrote {}/summary.json, orbit.csv{}\n",
        orbit.period_multiple, orbit.stable ? "stable" : "unstable", orbit.events.size(),
        orbit.residual, orbit.history.back().iteration, mus, o.out,
        o.no_figure ? "" : ", orbit.png");
  }
  return kOk;
}

}  // namespace

Runner addPeriodicCommand(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "periodic",
      "A periodic orbit through impacts by Newton shooting on the stroboscopic map P_k(x) = x, "
      "its impacts, minimum gaps and Floquet multipliers; docs/periodic.md");
  auto o = std::make_shared<PeriodicCliOptions>();
  o->source.addOptions(*cmd);
  cmd->add_option("--period-multiple", o->orbit.map.period_multiple,
                  "k: the orbit's period is k forcing periods")
      ->capture_default_str();
  cmd->add_option("--x0", o->x0, "Initial guess q_1..q_f,u_1..u_f at t = 0 (mod T)");
  cmd->add_option("--from-run", o->from_run,
                  "Initial guess: the master's state after this long a run [s] from its initial "
                  "state (rounded down to whole forcing periods)");
  cmd->add_option("--transient-periods", o->transient_periods,
                  "Initial guess without --x0 / --from-run: the master's state after this many "
                  "forcing periods")
      ->capture_default_str();
  cmd->add_option("--tolerance", o->orbit.tolerance,
                  "Converged when a full Newton step |dx|_inf <= tolerance * max(1, |x|_inf)")
      ->capture_default_str();
  cmd->add_option("--max-iterations", o->orbit.max_iterations, "Newton iterations at most")
      ->capture_default_str();
  cmd->add_option("--grazing-gap-tol", o->orbit.grazing_gap_tolerance,
                  "Refuse an orbit whose flight comes within this times the gap scale of a "
                  "contact without impacting")
      ->capture_default_str();
  cmd->add_option("--grazing-velocity-tol", o->orbit.grazing_velocity_tolerance,
                  "Refuse an orbit with an impact velocity below this times the velocity scale")
      ->capture_default_str();
  cmd->add_option("--samples", o->orbit.samples_per_period,
                  "Samples per forcing period (orbit.csv, the minimum gaps)")
      ->capture_default_str();
  cmd->add_option("--out", o->out, "Output directory")->required();
  cmd->add_flag("--quiet", o->quiet, "No progress lines on stderr");
  cmd->add_flag("--no-figure", o->no_figure, "Do not run gnuplot");
  return [o, cmd] {
    o->command_line = commandLine(*cmd, "impactkit periodic");
    return runPeriodic(*o);
  };
}

}  // namespace impactkit::cli
