// impactkit impact: one impact of the system's law, printed as JSON.

#include <nlohmann/json.hpp>

#include <iostream>
#include <memory>

#include "cli_support.hpp"
#include "commands.hpp"
#include "impactkit/core/model/single_impact.hpp"

namespace impactkit::cli {
namespace {

nlohmann::json toJson(const Eigen::VectorXd& v) {
  return nlohmann::json(std::vector<double>(v.data(), v.data() + v.size()));
}

struct ImpactOptions {
  SystemSource source;
  std::string gamma_minus;
  std::string closed;
  std::string law;
  std::string restitution;
  double consistency_tolerance = 1e-12;
};

int runImpact(const ImpactOptions& o) {
  const auto system = o.source.load();
  // The checks and the evaluation are the library's (core/model/single_impact.hpp), as in
  // Python; its field paths name --consistency-tolerance, --gamma-minus, --closed (field_flags).
  core::SingleImpactRequest rq;
  rq.consistency_tolerance = o.consistency_tolerance;
  rq.law = impactLawWithOverrides(system, o.law, o.restitution);
  rq.gamma_minus = parseVector(o.gamma_minus, "--gamma-minus");
  if (!o.closed.empty()) rq.closed = parseIndexList(o.closed, "--closed");
  const core::SingleImpact impact = core::evaluateImpact(system, rq);
  const laws::ImpactOutcome& outcome = impact.outcome;

  nlohmann::json j;
  j["law"] = laws::toString(impact.law.kind);
  j["restitution"] = toJson(impact.law.restitution);
  j["closed"] = impact.closed.indices();
  j["gamma_minus"] = toJson(rq.gamma_minus);
  j["gamma_plus"] = toJson(outcome.gamma_plus);
  j["Lambda"] = toJson(outcome.Lambda);
  if (impact.law.kind == laws::ImpactLawKind::Poisson) {
    j["Lambda_C"] = toJson(outcome.Lambda_C);
    j["Lambda_E"] = toJson(outcome.Lambda_E);
    j["gamma_C"] = toJson(outcome.gamma_C);
  }
  j["T_minus"] = impact.T_minus;
  j["T_plus"] = impact.T_plus;
  j["kinematically_consistent"] = impact.kinematically_consistent;
  j["complementarity_residual"] = outcome.complementarity_residual;
  std::cout << j.dump() << '\n';
  return kOk;
}

}  // namespace

Runner addImpactCommand(CLI::App& app) {
  auto* cmd =
      app.add_subcommand("impact", "Evaluate one impact of the system's impact law (eqs. 12-16)");
  auto o = std::make_shared<ImpactOptions>();
  o->source.addOptions(*cmd);
  cmd->add_option("--gamma-minus", o->gamma_minus,
                  "Pre-impact constraint velocities v1,v2,... (one per contact)")
      ->required();
  cmd->add_option("--closed", o->closed, "Closed contacts i,j,... numbered from 0 (default: all)");
  cmd->add_option("--law", o->law, "Impact law: newton | poisson (default: the system's)");
  cmd->add_option("--restitution", o->restitution,
                  "Restitution coefficients e1,e2,... in [0, 1] (default: the system's)");
  cmd->add_option("--consistency-tolerance", o->consistency_tolerance,
                  "gamma+_i >= -tol * max(|gamma-|_inf, 1) counts as kinematically consistent; tol "
                  "in [0, 1e-3]")
      ->capture_default_str();
  return [o] { return runImpact(*o); };
}

}  // namespace impactkit::cli
