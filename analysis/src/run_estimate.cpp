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

double trialLineBytes(int dofs) {
  constexpr double kEnvelope = 101.0;  // trial_store.hpp's kEnvelopePoints
  constexpr double kScalars = 30.0;
  constexpr double kKeys = 400.0;
  return kBytesPerCsvValue * (kEnvelope + 4.0 * dofs + kScalars) + kKeys;
}

void checkStudyLimits(const RunEstimate& per_trial, double trials, int dofs,
                      const StudyLimits& limits) {
  const double steps = trials * per_trial.steps;
  if (!(steps <= limits.max_trial_steps)) {
    throw RunTooLarge(
        "monte_carlo.trials, t_end",
        fmt::format("the study needs at least {:g} trials x {:.3g} integrator steps = {:.3g} "
                    "steps (estimate), above the limit of {:.3g} steps for a study",
                    trials, per_trial.steps, steps, limits.max_trial_steps));
  }
  const double bytes = trials * trialLineBytes(dofs);
  if (!(bytes <= limits.max_output_bytes)) {
    throw RunTooLarge(
        "monte_carlo.trials",
        fmt::format("trials.jsonl would hold {:g} trials x {:.0f} bytes = {:.3g} bytes "
                    "(estimate), above the limit of {:.3g} bytes",
                    trials, trialLineBytes(dofs), bytes, limits.max_output_bytes));
  }
}

}  // namespace impactkit::analysis
