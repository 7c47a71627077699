// impactkit continue: pseudo-arclength continuation of a periodic orbit of the stroboscopic map
// P_k in one parameter, with period doublings, folds, Neimark-Sacker points and grazings
// located, and branch switching at period doublings (analysis/continuation.hpp,
// docs/periodic.md): branches.csv (written as it goes), summary.json, branches.png / .svg. The
// study is analysis::runContinuationStudy (Python's too); this file parses flags and prints.

#include <fmt/format.h>
#include <iostream>
#include <memory>
#include <string>

#include "cli_support.hpp"
#include "commands.hpp"
#include "impactkit/analysis/continuation_study.hpp"
#include "interrupt.hpp"

namespace impactkit::cli {

namespace {

struct ContinueCliOptions {
  SystemSource source;
  analysis::ContinuationStudyRequest rq;
  std::string x0;
  std::string out;
  bool quiet = false;
  bool no_figure = false;
};

int runContinue(ContinueCliOptions& o) {
  checkOutOption(o.out);
  analysis::ContinuationStudyRequest& rq = o.rq;
  analysis::prepareContinuationStudy(rq);
  setPhase("loading the system");
  const core::SystemDescription description = o.source.loadDescription();
  if (!o.x0.empty()) rq.guess.x0 = parseVector(o.x0, "--x0");
  rq.out = o.out;
  rq.figure = !o.no_figure;
  rq.stop = &installInterruptHandlers();
  rq.on_phase = [](const std::string& phase) { setPhase(phase); };
  const std::string name = rq.continuation.parameter.name();
  const bool quiet = o.quiet;
  rq.on_point = [quiet, name](const analysis::ContinuationPoint& p, std::size_t rows) {
    if (!quiet && (p.event != analysis::ContinuationEvent::None || rows % 20 == 0))
      std::cerr << fmt::format(
          "continue: branch {} (period {}) point {}: {} = {:.10g}, norm "
          "{:.6g}, {}{}{}\n",
          p.branch, p.period_multiple, p.index, name, p.parameter, p.norm,
          p.stable ? "stable" : "unstable",
          p.event == analysis::ContinuationEvent::None ? "" : ", ", analysis::eventLabel(p.event));
  };
  const analysis::ContinuationStudyOutcome outcome =
      analysis::runContinuationStudy(description, rq);
  if (outcome.result.interrupted) {
    std::cerr << fmt::format(
        "impactkit continue: interrupted after {} points; branches.csv and summary.json keep "
        "them\n",
        outcome.points);
    return interruptExitCode();
  }
  if (!o.quiet) {
    for (const auto& b : outcome.result.branches)
      std::cerr << fmt::format("continue: branch {} (period {}): {} points, {}\n", b.id,
                               b.period_multiple, b.points.size(), b.stop_reason);
    std::cerr << fmt::format("continue: {} special points; wrote {}/branches.csv, summary.json{}\n",
                             outcome.result.specialPoints().size(), o.out,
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
  cmd->add_option("--parameter", o->rq.parameter,
                  "The parameter: " + analysis::systemParameterNames())
      ->required();
  cmd->add_option("--from", o->rq.continuation.from, "The branch starts at this parameter value")
      ->required();
  cmd->add_option("--to", o->rq.continuation.to, "... and runs toward this one (it ends there)")
      ->required();
  cmd->add_option("--period-multiple", o->rq.continuation.orbit.map.period_multiple,
                  "k: the first orbit's period is k forcing periods")
      ->capture_default_str();
  cmd->add_option(
      "--x0", o->x0,
      "Initial guess q_1..q_f,u_1..u_f at t = 0 (mod T) of the first orbit (at --from)");
  cmd->add_option("--transient-periods", o->rq.guess.transient_periods,
                  "Initial guess without --x0: the master's state after this many forcing periods "
                  "(at --from)")
      ->capture_default_str();
  cmd->add_option("--step", o->rq.continuation.initial_step, "Initial arclength step in (x, p)")
      ->capture_default_str();
  cmd->add_option("--min-step", o->rq.continuation.min_step,
                  "Smallest step: below it the branch ends")
      ->capture_default_str();
  cmd->add_option("--max-step", o->rq.continuation.max_step, "Largest step")->capture_default_str();
  cmd->add_option("--max-points", o->rq.continuation.max_points, "Points per branch at most")
      ->capture_default_str();
  cmd->add_option("--corrector-tol", o->rq.continuation.corrector_tolerance,
                  "Corrector converged when |dy|_inf <= this * max(1, |y|_inf)")
      ->capture_default_str();
  cmd->add_option("--location-tol", o->rq.continuation.location_tolerance,
                  "Special points located to this in arclength (and so in the parameter)")
      ->capture_default_str();
  cmd->add_option("--parameter-step", o->rq.continuation.parameter_step,
                  "Relative step of the central differences dP/dp")
      ->capture_default_str();
  cmd->add_flag("--switch-branches", o->rq.continuation.switch_branches,
                "At each period doubling, continue the period-2k branch too");
  cmd->add_option("--switch-eps", o->rq.continuation.switch_eps,
                  "Branch switching starts from x* + eps v (v the unit eigenvector of mu = -1)")
      ->capture_default_str();
  cmd->add_option("--max-period-multiple", o->rq.continuation.max_period_multiple,
                  "Branch switching up to this period multiple")
      ->capture_default_str();
  cmd->add_option("--max-branches", o->rq.continuation.max_branches,
                  "Branches at most (with switching)")
      ->capture_default_str();
  cmd->add_option("--grazing-velocity-tol", o->rq.continuation.orbit.grazing_velocity_tolerance,
                  "An impact with |gamma-| below this times the velocity scale is grazing (also "
                  "the first orbit's shooting)")
      ->capture_default_str();
  cmd->add_option("--grazing-gap-tol", o->rq.continuation.orbit.grazing_gap_tolerance,
                  "The first orbit's shooting refuses a flight this close to a contact")
      ->capture_default_str();
  cmd->add_option("--grazing-stop", o->rq.continuation.grazing_measure_stop,
                  "A branch whose corrector fails where the grazing measure is below this ends "
                  "there as a grazing point")
      ->capture_default_str();
  cmd->add_option("--samples", o->rq.continuation.orbit.samples_per_period,
                  "Samples per forcing period (event sequence, minimum gaps, norm)")
      ->capture_default_str();
  cmd->add_option("--out", o->out, "Output directory")->required();
  cmd->add_flag("--quiet", o->quiet, "No progress lines on stderr");
  cmd->add_flag("--no-figure", o->no_figure, "Do not run gnuplot");
  return [o, cmd] {
    o->rq.command_line = commandLine(*cmd, "impactkit continue");
    return runContinue(*o);
  };
}

}  // namespace impactkit::cli
