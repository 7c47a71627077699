// impactkit impact: one impact of the system's law, printed as JSON.

#include <fmt/format.h>

#include <nlohmann/json.hpp>

#include <iostream>
#include <memory>

#include "cli_support.hpp"
#include "commands.hpp"
#include "impactkit/laws/impact_map.hpp"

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
  // A relative slack on gamma+ >= 0: round-off is ~1e-15; beyond 1e-3 an inconsistent
  // (penetrating) post-impact velocity would pass as consistent.
  if (!(o.consistency_tolerance >= 0.0 && o.consistency_tolerance <= 1e-3)) {
    throw BadInput(fmt::format("--consistency-tolerance: {:g} (must be in [0, 1e-3])",
                               o.consistency_tolerance));
  }
  const auto system = o.source.load();
  const int m = system.contacts();
  const laws::ImpactLaw law = impactLawWithOverrides(system, o.law, o.restitution);
  const Eigen::VectorXd gamma_minus = parseVector(o.gamma_minus, "--gamma-minus");
  if (gamma_minus.size() != m) {
    throw BadInput("--gamma-minus: " + std::to_string(gamma_minus.size()) + " entries for " +
                   std::to_string(m) + " contacts");
  }
  laws::ContactSet closed = laws::ContactSet::all(m);
  if (!o.closed.empty()) {
    closed = laws::ContactSet(parseIndexList(o.closed, "--closed"));
    if (closed.requiredContacts() > m) {
      throw BadInput("--closed: contact " + std::to_string(closed.requiredContacts() - 1) +
                     " does not exist (" + contactRange(m) + ")");
    }
  }
  const auto outcome = laws::applyImpactLaw(law, system.delassus(), gamma_minus, closed);
  const double T_minus = laws::constraintKineticEnergy(system.delassusFactor(), gamma_minus);
  const double T_plus = laws::constraintKineticEnergy(system.delassusFactor(), outcome.gamma_plus);
  const double scale = std::max(gamma_minus.cwiseAbs().maxCoeff(), 1.0);
  bool consistent = true;
  for (int j : closed)
    consistent = consistent && outcome.gamma_plus(j) >= -o.consistency_tolerance * scale;

  nlohmann::json j;
  j["law"] = laws::toString(law.kind);
  j["restitution"] = toJson(law.restitution);
  j["closed"] = closed.indices();
  j["gamma_minus"] = toJson(gamma_minus);
  j["gamma_plus"] = toJson(outcome.gamma_plus);
  j["Lambda"] = toJson(outcome.Lambda);
  if (law.kind == laws::ImpactLawKind::Poisson) {
    j["Lambda_C"] = toJson(outcome.Lambda_C);
    j["Lambda_E"] = toJson(outcome.Lambda_E);
    j["gamma_C"] = toJson(outcome.gamma_C);
  }
  j["T_minus"] = T_minus;
  j["T_plus"] = T_plus;
  j["kinematically_consistent"] = consistent;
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
