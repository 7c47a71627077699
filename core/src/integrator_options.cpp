#include "impactkit/core/integrator_options.hpp"

#include <cmath>
#include <stdexcept>

namespace impactkit::core {

std::string toString(IntegrationMethod method) {
  return method == IntegrationMethod::Adams ? "adams" : "bdf";
}

IntegrationMethod integrationMethodFromString(const std::string& name) {
  if (name == "adams") return IntegrationMethod::Adams;
  if (name == "bdf") return IntegrationMethod::Bdf;
  throw std::invalid_argument("unknown integration method '" + name + "' (known: adams, bdf)");
}

std::string toString(IntegratorKind kind) {
  switch (kind) {
    case IntegratorKind::Cvode: return "cvode";
    case IntegratorKind::Exact: return "exact";
    case IntegratorKind::TimeStep: return "timestep";
  }
  return "unknown";
}

IntegratorKind integratorKindFromString(const std::string& name) {
  if (name == "cvode") return IntegratorKind::Cvode;
  if (name == "exact") return IntegratorKind::Exact;
  if (name == "timestep") return IntegratorKind::TimeStep;
  throw std::invalid_argument("unknown integrator '" + name + "' (known: cvode, exact, timestep)");
}

std::string toString(TimeSteppingScheme scheme) {
  return scheme == TimeSteppingScheme::VPreserving ? "v-preserving" : "moreau-jean";
}

TimeSteppingScheme timeSteppingSchemeFromString(const std::string& name) {
  if (name == "v-preserving") return TimeSteppingScheme::VPreserving;
  if (name == "moreau-jean") return TimeSteppingScheme::MoreauJean;
  throw std::invalid_argument("unknown time-stepping scheme '" + name +
                              "' (known: v-preserving, moreau-jean)");
}

namespace {
void requirePositive(double value, const char* name) {
  if (!std::isfinite(value) || !(value > 0.0)) {
    throw std::invalid_argument(std::string(name) + ": must be finite and > 0");
  }
}
}  // namespace

void validateSimulationOptions(const SimulationOptions& o) {
  requirePositive(o.integrator.rtol, "rtol");
  requirePositive(o.integrator.atol, "atol");
  if (!std::isfinite(o.integrator.max_step) || o.integrator.max_step < 0.0) {
    throw std::invalid_argument("max_step: must be finite and >= 0 (0 = automatic)");
  }
  requirePositive(o.integrator.time_stepping.step, "time_stepping.step");
  if (!std::isfinite(o.integrator.time_stepping.theta) || o.integrator.time_stepping.theta < 0.0 ||
      o.integrator.time_stepping.theta > 1.0) {
    throw std::invalid_argument("time_stepping.theta: must be in [0, 1]");
  }
  if (o.integrator.max_internal_steps < 1) {
    throw std::invalid_argument("max_internal_steps: must be >= 1");
  }
  requirePositive(o.dt_output, "dt_output");
  for (double t : o.extra_output_times) {
    if (!std::isfinite(t) || t < 0.0) {
      throw std::invalid_argument("extra_output_times: every time must be finite and >= 0");
    }
  }
  requirePositive(o.gap_tolerance, "gap_tolerance");
  requirePositive(o.root_offset, "root_offset");
  if (o.root_offset >= o.gap_tolerance) {
    throw std::invalid_argument("root_offset: must be below gap_tolerance");
  }
  requirePositive(o.contact_velocity_tolerance, "contact_velocity_tolerance");
  requirePositive(o.zeno_velocity_tolerance, "zeno_velocity_tolerance");
  if (o.zeno_velocity_tolerance >= 1.0) {
    throw std::invalid_argument("zeno_velocity_tolerance: must be below 1");
  }
  requirePositive(o.force_tolerance, "force_tolerance");
  if (o.max_events_per_second < 1) {
    throw std::invalid_argument("max_events_per_second: must be >= 1");
  }
}

}  // namespace impactkit::core
