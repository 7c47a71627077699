#include "impactkit/analysis/run_estimate.hpp"

#include <fmt/format.h>

#include "impactkit/core/engine/master_simulation.hpp"

namespace impactkit::analysis {

RunEstimate estimateRun(const core::LinearLagrangianSystem& system, double t_end,
                        const core::SimulationOptions& options, bool has_master, bool has_slave) {
  const int f = system.dofs();
  const int m = system.contacts();
  RunEstimate e;
  e.columns = 2;  // t, kind
  if (has_master) e.columns += 2 * f + m;
  if (has_slave) e.columns += 2 * f + m;
  if (has_master && has_slave) e.columns += 1 + f;  // V, V_1..V_f
  e.grid_samples = t_end / options.dt_output + 1.0;
  e.output_bytes = e.grid_samples * e.columns * kBytesPerCsvValue;
  if (options.integrator.kind == core::IntegratorKind::TimeStep) {
    e.step = options.integrator.time_stepping.step;
  } else {
    e.step = options.integrator.max_step > 0.0 ? options.integrator.max_step
                                               : core::automaticMaxStep(system);
  }
  e.steps = t_end / e.step;
  return e;
}

void checkRunLimits(const RunEstimate& e, const core::SimulationOptions& options,
                    const RunLimits& limits) {
  if (!(e.output_bytes <= limits.max_output_bytes)) {
    throw RunTooLarge(
        "t_end, dt_output",
        fmt::format(
            "the output grid would hold {:.3g} samples x {} columns = {:.3g} bytes "
            "(estimate, {} bytes per value), above the limit of {:.3g} bytes (dt_output = {:g})",
            e.grid_samples, e.columns, e.output_bytes, kBytesPerCsvValue, limits.max_output_bytes,
            options.dt_output));
  }
  if (!(e.steps <= limits.max_steps)) {
    const bool stepper = options.integrator.kind == core::IntegratorKind::TimeStep;
    throw RunTooLarge(
        stepper ? "t_end, integrator.time_stepping.step" : "t_end, integrator.max_step",
        fmt::format("the run needs at least {:.3g} integrator steps (t_end / {} = {:g} s), above "
                    "the limit of {:.3g} steps",
                    e.steps,
                    stepper
                        ? "step"
                        : (options.integrator.max_step > 0.0 ? "max_step" : "automatic max_step"),
                    e.step, limits.max_steps));
  }
}

}  // namespace impactkit::analysis
