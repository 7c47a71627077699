#include "impactkit/analysis/continuation_study.hpp"

#include <fmt/format.h>

#include "impactkit/analysis/atomic_file.hpp"
#include "impactkit/analysis/continuation_report.hpp"
#include "impactkit/analysis/gnuplot.hpp"
#include "impactkit/analysis/poincare_map.hpp"
#include "impactkit/analysis/system_parameter.hpp"

namespace impactkit::analysis {

void prepareContinuationStudy(ContinuationStudyRequest& request) {
  ContinuationOptions& c = request.continuation;
  c.parameter = parseSystemParameter(request.parameter);
  c.orbit.map.tangent.grazing_tolerance = c.orbit.grazing_velocity_tolerance;
  validateContinuationOptions(c);
}

ContinuationStudyOutcome runContinuationStudy(const core::SystemDescription& system,
                                              const ContinuationStudyRequest& request) {
  ContinuationStudyRequest rq = request;
  prepareContinuationStudy(rq);
  ContinuationOptions& c = rq.continuation;
  auto phase = [&](const std::string& name) {
    if (rq.on_phase) rq.on_phase(name);
  };
  checkSystemParameter(c.parameter, system);
  const core::LinearLagrangianSystem at_from = systemAtParameter(c.parameter, system, c.from);
  const StroboscopicMap map(at_from, c.orbit.map);
  phase("running the transient");
  const Eigen::VectorXd guess = periodicInitialGuess(map, system, rq.guess).x;
  const bool files = !rq.out.empty();
  if (files) prepareOutputDirectory(rq.out, continuationOutputFiles());
  ContinuationStudyOutcome outcome;
  outcome.branches_csv = branchesCsvHeader(map.dimension());
  if (files) writeFileAtomically(rq.out / "branches.csv", outcome.branches_csv);
  c.on_point = [&](const ContinuationPoint& p) {
    outcome.branches_csv += branchesCsvRow(p);
    if (files) writeFileAtomically(rq.out / "branches.csv", outcome.branches_csv);
    ++outcome.points;
    if (rq.on_point) rq.on_point(p, outcome.points);
    return rq.stop == nullptr || !rq.stop->load();
  };
  phase("continuing");
  outcome.result = continuePeriodicOrbit(system, guess, c);
  phase("writing");
  outcome.summary_json = continuationSummaryJson(system.name, c, outcome.result, rq.command_line);
  if (!files) return outcome;
  writeFileAtomically(rq.out / "summary.json", outcome.summary_json);
  if (outcome.result.interrupted || !rq.figure) return outcome;
  const std::string unit = c.parameter.unit();
  const std::string label = c.parameter.name() + (unit.empty() ? "" : " [" + unit + "]");
  runGnuplot(rq.out, "branches",
             continuationFigureScript(outcome.result, label,
                                      fmt::format("{}: periodic orbits continued in {}",
                                                  system.name, c.parameter.name())));
  return outcome;
}

}  // namespace impactkit::analysis
