// impactkit continue: pseudo-arclength continuation of a periodic orbit of the stroboscopic map
// P_k in one parameter, with period doublings, folds, Neimark-Sacker points and grazings
// located, and branch switching at period doublings (analysis/continuation.hpp,
// docs/periodic.md): branches.csv (written as it goes), summary.json, branches.png / .svg.

#include <fmt/format.h>
#include <cmath>
#include <iostream>
#include <memory>
#include <string>

#include "cli_support.hpp"
#include "commands.hpp"
#include "impactkit/analysis/atomic_file.hpp"
#include "impactkit/analysis/continuation.hpp"
#include "impactkit/analysis/continuation_report.hpp"
#include "impactkit/analysis/gnuplot.hpp"
#include "impactkit/analysis/study_setup.hpp"
#include "interrupt.hpp"

namespace impactkit::cli {

namespace {

struct ContinueCliOptions {
  SystemSource source;
  analysis::ContinuationOptions c;
  std::string parameter;
  std::string x0;
  int transient_periods = 100;
  std::string out;
  bool quiet = false;
  bool no_figure = false;
  std::string command_line;
};

int runContinue(ContinueCliOptions& o) {
  checkOutOption(o.out);
  o.c.parameter = analysis::parseSystemParameter(o.parameter);
  o.c.orbit.map.tangent.grazing_tolerance = o.c.orbit.grazing_velocity_tolerance;
  analysis::validateContinuationOptions(o.c);
  setPhase("loading the system");
  const core::SystemDescription description = o.source.loadDescription();
  analysis::checkSystemParameter(o.c.parameter, description);
  const core::LinearLagrangianSystem at_from =
      analysis::systemAtParameter(o.c.parameter, description, o.c.from);
  const analysis::StroboscopicMap map(at_from, o.c.orbit.map);
  // The guess: --x0, or the master after a transient (shared with periodic and Python).
  analysis::PeriodicGuessSetup guess_setup;
  if (!o.x0.empty()) guess_setup.x0 = parseVector(o.x0, "--x0");
  guess_setup.transient_periods = o.transient_periods;
  setPhase("running the transient");
  const Eigen::VectorXd guess = analysis::periodicInitialGuess(map, description, guess_setup).x;
  analysis::prepareOutputDirectory(o.out, analysis::continuationOutputFiles());
  const std::filesystem::path dir(o.out);
  const std::atomic<bool>& interrupted = installInterruptHandlers();
  std::string csv = analysis::branchesCsvHeader(map.dimension());
  analysis::writeFileAtomically(dir / "branches.csv", csv);
  const bool quiet = o.quiet;
  std::size_t rows = 0;
  o.c.on_point = [&](const analysis::ContinuationPoint& p) {
    csv += analysis::branchesCsvRow(p);
    analysis::writeFileAtomically(dir / "branches.csv", csv);
    ++rows;
    if (!quiet && (p.event != analysis::ContinuationEvent::None || rows % 20 == 0))
      std::cerr << fmt::format(
          "continue: branch {} (period {}) point {}: {} = {:.10g}, norm "
          "{:.6g}, {}{}{}\n",
          p.branch, p.period_multiple, p.index, o.c.parameter.name(), p.parameter, p.norm,
          p.stable ? "stable" : "unstable",
          p.event == analysis::ContinuationEvent::None ? "" : ", ", analysis::eventLabel(p.event));
    return !interrupted.load();
  };
  setPhase("continuing");
  const analysis::ContinuationResult result =
      analysis::continuePeriodicOrbit(description, guess, o.c);
  setPhase("writing");
  analysis::writeFileAtomically(
      dir / "summary.json",
      analysis::continuationSummaryJson(description.name, o.c, result, o.command_line));
  if (result.interrupted) {
    std::cerr << fmt::format(
        "impactkit continue: interrupted after {} points; branches.csv and summary.json keep "
        "them\n",
        rows);
    return interruptExitCode();
  }
  if (!o.no_figure) {
    const std::string unit = o.c.parameter.unit();
    const std::string label = o.c.parameter.name() + (unit.empty() ? "" : " [" + unit + "]");
    analysis::runGnuplot(
        dir, "branches",
        analysis::continuationFigureScript(result, label,
                                           fmt::format("{}: periodic orbits continued in {}",
                                                       description.name, o.c.parameter.name())));
  }
  if (!o.quiet) {
    for (const auto& b : result.branches)
      std::cerr << fmt::format("continue: branch {} (period {}): {} points, {}\n", b.id,
                               b.period_multiple, b.points.size(), b.stop_reason);
    std::cerr << fmt::format("continue: {} special points; wrote {}/branches.csv, summary.json{}\n",
                             result.specialPoints().size(), o.out,
                             o.no_figure ? "" : ", branches.png");
  }
  return kOk;
}

}  // namespace

Runner addContinueCommand(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "continue",
      "Pseudo-arclength continuation of a periodic orbit in one parameter: period doublings, "
      "folds, Neimark-Sacker points and grazings located, branch switching at period "
      "doublings; docs/periodic.md");
  auto o = std::make_shared<ContinueCliOptions>();
  o->source.addOptions(*cmd);
  cmd->add_option("--parameter", o->parameter, "The parameter: " + analysis::systemParameterNames())
      ->required();
  cmd->add_option("--from", o->c.from, "The branch starts at this parameter value")->required();
  cmd->add_option("--to", o->c.to, "... and runs toward this one (it ends there)")->required();
  cmd->add_option("--period-multiple", o->c.orbit.map.period_multiple,
                  "k: the first orbit's period is k forcing periods")
      ->capture_default_str();
  cmd->add_option(
      "--x0", o->x0,
      "Initial guess q_1..q_f,u_1..u_f at t = 0 (mod T) of the first orbit (at --from)");
  cmd->add_option("--transient-periods", o->transient_periods,
                  "Initial guess without --x0: the master's state after this many forcing periods "
                  "(at --from)")
      ->capture_default_str();
  cmd->add_option("--step", o->c.initial_step, "Initial arclength step in (x, p)")
      ->capture_default_str();
  cmd->add_option("--min-step", o->c.min_step, "Smallest step: below it the branch ends")
      ->capture_default_str();
  cmd->add_option("--max-step", o->c.max_step, "Largest step")->capture_default_str();
  cmd->add_option("--max-points", o->c.max_points, "Points per branch at most")
      ->capture_default_str();
  cmd->add_option("--corrector-tol", o->c.corrector_tolerance,
                  "Corrector converged when |dy|_inf <= this * max(1, |y|_inf)")
      ->capture_default_str();
  cmd->add_option("--location-tol", o->c.location_tolerance,
                  "Special points located to this in arclength (and so in the parameter)")
      ->capture_default_str();
  cmd->add_option("--parameter-step", o->c.parameter_step,
                  "Relative step of the central differences dP/dp")
      ->capture_default_str();
  cmd->add_flag("--switch-branches", o->c.switch_branches,
                "At each period doubling, continue the period-2k branch too");
  cmd->add_option("--switch-eps", o->c.switch_eps,
                  "Branch switching starts from x* + eps v (v the unit eigenvector of mu = -1)")
      ->capture_default_str();
  cmd->add_option("--max-period-multiple", o->c.max_period_multiple,
                  "Branch switching up to this period multiple")
      ->capture_default_str();
  cmd->add_option("--max-branches", o->c.max_branches, "Branches at most (with switching)")
      ->capture_default_str();
  cmd->add_option("--grazing-velocity-tol", o->c.orbit.grazing_velocity_tolerance,
                  "An impact with |gamma-| below this times the velocity scale is grazing (also "
                  "the first orbit's shooting)")
      ->capture_default_str();
  cmd->add_option("--grazing-gap-tol", o->c.orbit.grazing_gap_tolerance,
                  "The first orbit's shooting refuses a flight this close to a contact")
      ->capture_default_str();
  cmd->add_option("--grazing-stop", o->c.grazing_measure_stop,
                  "A branch whose corrector fails where the grazing measure is below this ends "
                  "there as a grazing point")
      ->capture_default_str();
  cmd->add_option("--samples", o->c.orbit.samples_per_period,
                  "Samples per forcing period (event sequence, minimum gaps, norm)")
      ->capture_default_str();
  cmd->add_option("--out", o->out, "Output directory")->required();
  cmd->add_flag("--quiet", o->quiet, "No progress lines on stderr");
  cmd->add_flag("--no-figure", o->no_figure, "Do not run gnuplot");
  return [o, cmd] {
    o->command_line = commandLine(*cmd, "impactkit continue");
    return runContinue(*o);
  };
}

}  // namespace impactkit::cli
