#include "impactkit/core/integrators/integrator_options.hpp"

#include <fmt/format.h>

#include <cmath>
#include <limits>
#include <stdexcept>

#include "impactkit/laws/errors.hpp"

namespace impactkit::core {

// The names live in the tables next to the enums (integrator_options.hpp); these wrappers keep
// the historical fallbacks of toString for a value outside the enum.

std::string toString(IntegrationMethod method) {
  return std::string(laws::enumName(method, "bdf"));
}

IntegrationMethod integrationMethodFromString(const std::string& name, const std::string& field) {
  return laws::enumFromName<IntegrationMethod>(name, "integration method", field);
}

std::string toString(IntegratorKind kind) {
  return std::string(laws::enumName(kind));
}

IntegratorKind integratorKindFromString(const std::string& name, const std::string& field) {
  return laws::enumFromName<IntegratorKind>(name, "integrator", field);
}

std::string toString(TimeSteppingScheme scheme) {
  return std::string(laws::enumName(scheme, "moreau-jean"));
}

TimeSteppingScheme timeSteppingSchemeFromString(const std::string& name, const std::string& field) {
  return laws::enumFromName<TimeSteppingScheme>(name, "time-stepping scheme", field);
}

namespace {
void requirePositive(double value, const char* name) {
  if (!std::isfinite(value) || !(value > 0.0)) {
    throw laws::InputError(name, "must be finite and > 0");
  }
}

/// SUNDIALS' UNIT_ROUNDOFF for double (DBL_EPSILON). CVODE's error test needs
/// uround * |y|_WRMS <= 1 with weights 1 / (rtol |y_i| + atol): with rtol below it the test
/// cannot pass on any state of size >> atol and CVODE stops with CV_TOO_MUCH_ACC. No other
/// integrator resolves a relative change below it either.
constexpr double kUnitRoundOff = std::numeric_limits<double>::epsilon();

/// Upper bounds of the tolerances (docs/simulation.md). Above them a run still completes, but
/// with an error control or a cut-off that no longer resolves the events (rtol 10 and atol 1e10
/// give 1-2 events where the double mass has 200).
constexpr double kMaxRelativeTolerance = 1e-2;
constexpr double kMaxAbsoluteTolerance = 1e-2;
constexpr double kMaxFractionTolerance = 1e-2;

/// A tolerance that is a fraction of a run's scale: in (0, kMaxFractionTolerance].
void requireFraction(double value, const char* name) {
  requirePositive(value, name);
  if (value > kMaxFractionTolerance) {
    throw laws::InputError(
        name, fmt::format("{:g} is above {:g} (must be in (0, {:g}]: a fraction of the run's "
                          "scale beyond it cuts off or merges real events)",
                          value, kMaxFractionTolerance, kMaxFractionTolerance));
  }
}
}  // namespace

void validateSimulationOptions(const SimulationOptions& o) {
  requirePositive(o.integrator.rtol, "integrator.rtol");
  if (o.integrator.rtol < kUnitRoundOff) {
    throw laws::InputError("integrator.rtol",
                           fmt::format("below the unit round-off {:.2g} (got {}; no integrator can "
                                       "meet it)",
                                       kUnitRoundOff, o.integrator.rtol));
  }
  if (o.integrator.rtol > kMaxRelativeTolerance) {
    throw laws::InputError(
        "integrator.rtol",
        fmt::format(
            "{:g} is above {:g} (must be in [{:.2g}, {:g}]: a looser relative "
            "tolerance lets the error test pass on steps that miss impacts, the run's events are "
            "then meaningless)",
            o.integrator.rtol, kMaxRelativeTolerance, kUnitRoundOff, kMaxRelativeTolerance));
  }
  // atol is in the state's units, so it has no scale-free floor: with rtol >= the unit
  // round-off a tiny atol only makes the test relative. atol = 0 is refused although CVODE
  // accepts it: velocities and error states pass through zero, where a pure relative test
  // demands exact arithmetic.
  requirePositive(o.integrator.atol, "integrator.atol");
  if (o.integrator.atol > kMaxAbsoluteTolerance) {
    throw laws::InputError(
        "integrator.atol",
        fmt::format(
            "{:g} is above {:g} (must be in (0, {:g}] in the state's units: a larger "
            "absolute tolerance accepts any step on states of the examples' size; rescale the "
            "system's units for states much larger than 1)",
            o.integrator.atol, kMaxAbsoluteTolerance, kMaxAbsoluteTolerance));
  }
  if (!std::isfinite(o.integrator.max_step) || o.integrator.max_step < 0.0) {
    throw laws::InputError("integrator.max_step", "must be finite and >= 0 (0 = automatic)");
  }
  requirePositive(o.integrator.time_stepping.step, "integrator.time_stepping.step");
  // Moreau-Jean's theta enters the smooth step through S = M + theta h C + theta^2 h^2 K
  // (time_stepping.cpp): the theta method on the first-order system. The step is well defined
  // for every theta in [0, 1], but it multiplies a mode of eigenvalue lambda by
  // R(h lambda) = (1 + (1 - theta) h lambda) / (1 - theta h lambda), and |R| <= 1 on the whole
  // left half-plane (A-stability) only for theta >= 1/2. Below 1/2,
  // |R(i w h)|^2 = (1 + (1 - theta)^2 w^2 h^2) / (1 + theta^2 w^2 h^2) > 1: an undamped mode
  // grows at every step and a lightly damped one unless h is small against its damping, so the
  // smooth step is not dissipative and V would grow without any impact. theta = 1/2 is the
  // trapezoidal (energy-conserving) smooth part, theta = 1 implicit Euler.
  const double theta = o.integrator.time_stepping.theta;
  if (!std::isfinite(theta)) {
    throw laws::InputError("integrator.time_stepping.theta", "must be finite, in [0.5, 1]");
  }
  if (theta < 0.5) {
    throw laws::InputError(
        "integrator.time_stepping.theta",
        fmt::format("{} is below 1/2 (must be in [0.5, 1]: below 1/2 the "
                    "theta method is not A-stable, undamped modes grow at every step)",
                    theta));
  }
  if (theta > 1.0) {
    throw laws::InputError("integrator.time_stepping.theta",
                           fmt::format("{} is above 1 (must be in [0.5, 1]: the theta point "
                                       "would lie beyond the step end)",
                                       theta));
  }
  if (o.integrator.max_internal_steps < 1) {
    throw laws::InputError("integrator.max_internal_steps", "must be >= 1");
  }
  requirePositive(o.dt_output, "dt_output");
  for (double t : o.extra_output_times) {
    if (!std::isfinite(t) || t < 0.0) {
      throw laws::InputError("extra_output_times", "every time must be finite and >= 0");
    }
  }
  requirePositive(o.gap_tolerance, "gap_tolerance");
  requirePositive(o.root_offset, "root_offset");
  if (o.root_offset >= o.gap_tolerance) {
    throw laws::InputError("root_offset", "must be below gap_tolerance");
  }
  requireFraction(o.contact_velocity_tolerance, "contact_velocity_tolerance");
  requireFraction(o.zeno_velocity_tolerance, "zeno_velocity_tolerance");
  requireFraction(o.force_tolerance, "force_tolerance");
  if (o.max_events_per_second < 1) {
    throw laws::InputError("max_events_per_second", "must be >= 1");
  }
}

}  // namespace impactkit::core
