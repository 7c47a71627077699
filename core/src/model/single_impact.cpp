#include "impactkit/core/model/single_impact.hpp"

#include <fmt/format.h>

#include <cmath>

#include "impactkit/laws/impact_map.hpp"

namespace impactkit::core {

SingleImpact evaluateImpact(const LinearLagrangianSystem& system, const SingleImpactRequest& rq) {
  if (!(rq.consistency_tolerance >= 0.0 && rq.consistency_tolerance <= 1e-3)) {
    throw laws::InputError("impact.consistency_tolerance",
                           fmt::format("{:g} (must be in [0, 1e-3])", rq.consistency_tolerance));
  }
  const int m = system.contacts();
  try {
    laws::validateImpactLaw(rq.law, m);
  } catch (const laws::InputError&) {
    throw;
  } catch (const std::invalid_argument& e) {
    throw laws::InputError("impact.restitution", e.what());
  }
  if (rq.gamma_minus.size() != m) {
    throw laws::InputError("impact.gamma_minus",
                           fmt::format("{} entries for {} contacts", rq.gamma_minus.size(), m));
  }
  if (!rq.gamma_minus.allFinite())
    throw laws::InputError("impact.gamma_minus", "entries must be finite");
  SingleImpact out;
  out.law = rq.law;
  out.closed = laws::ContactSet::all(m);
  if (rq.closed) {
    for (int j : *rq.closed) {
      if (j < 0 || j >= m) {
        throw laws::InputError("impact.closed",
                               fmt::format("contact {} does not exist ({})", j,
                                           m <= 0 ? std::string("the system has no contacts")
                                                  : fmt::format("contacts are 0..{}", m - 1)));
      }
    }
    out.closed = laws::ContactSet(*rq.closed);
  }
  out.outcome = laws::applyImpactLaw(rq.law, system.delassus(), rq.gamma_minus, out.closed);
  out.T_minus = laws::constraintKineticEnergy(system.delassusFactor(), rq.gamma_minus);
  out.T_plus = laws::constraintKineticEnergy(system.delassusFactor(), out.outcome.gamma_plus);
  const double scale = std::max(rq.gamma_minus.cwiseAbs().maxCoeff(), 1.0);
  for (int j : out.closed) {
    out.kinematically_consistent = out.kinematically_consistent &&
                                   out.outcome.gamma_plus(j) >= -rq.consistency_tolerance * scale;
  }
  return out;
}

}  // namespace impactkit::core
