#include "impactkit/analysis/measurement_run.hpp"

#include <cmath>

#include "impactkit/analysis/atomic_file.hpp"
#include "impactkit/core/engine/master_simulation.hpp"
#include "impactkit/core/integrators/cvode_integrator.hpp"
#include "impactkit/laws/errors.hpp"

namespace impactkit::analysis {

std::filesystem::path measureSidePath(const std::filesystem::path& out, const std::string& suffix) {
  std::string base = out.string();
  if (base.size() >= 4 && base.compare(base.size() - 4, 4, ".csv") == 0)
    base.erase(base.size() - 4);
  return base + suffix;
}

void checkMeasureRequest(MeasureRequest& request) {
  request.model.jitter_kind = jitterKindFromString(request.jitter_kind);
  if (request.t_end && (!std::isfinite(*request.t_end) || !(*request.t_end > 0.0)))
    throw laws::InputError("measurement.t_end", "must be a finite number > 0");
}

namespace {

/// The master's log over [0, t_end] (only the log is kept: one output interval).
core::EventLog simulateTruth(const core::LinearLagrangianSystem& system, const MeasureRequest& rq,
                             double t_end) {
  if (!system.description().master)
    throw laws::InputError("master",
                           "the system has no master initial state (master.q0, master.u0) to "
                           "simulate: give the true event log");
  core::SimulationOptions sim;
  sim.integrator.kind = core::integratorKindFromString(rq.integrator, "integrator.kind");
  if (sim.integrator.kind == core::IntegratorKind::TimeStep)
    throw laws::InputError("integrator.kind", "timestep is not event-driven (use cvode or exact)");
  sim.dt_output = t_end;
  core::RunHooks hooks;
  hooks.stop = rq.stop;
  // The exact flow polls no flag: each event is where a stop is seen.
  const std::atomic<bool>* stop = rq.stop;
  if (stop != nullptr)
    hooks.on_event = [stop](const core::Event& e) {
      if (stop->load()) throw core::RunStopped("measure: the master's run was stopped", e.t);
    };
  return core::simulateMaster(system, *system.description().master, t_end, sim, hooks).log;
}

}  // namespace

MeasureOutcome runMeasure(const core::LinearLagrangianSystem& system,
                          const MeasureRequest& request) {
  MeasureRequest rq = request;
  checkMeasureRequest(rq);
  auto phase = [&](const std::string& name) {
    if (rq.on_phase) rq.on_phase(name);
  };
  validateMeasurementModel(rq.model, system.contacts());
  phase("reading or simulating the true log");
  MeasureOutcome outcome;
  const bool given = rq.events.has_value() || !rq.events_file.empty();
  if (rq.events) {
    outcome.truth = *rq.events;
  } else if (!rq.events_file.empty()) {
    try {
      outcome.truth = core::EventLog::readCsvFile(rq.events_file, system.contacts());
    } catch (const core::EventLogError& e) {
      throw laws::InputError("measurement.events", e.what());
    }
  }
  if (rq.t_end) {
    outcome.t_end = *rq.t_end;
  } else if (given) {
    outcome.t_end = outcome.truth.empty() ? 0.0 : outcome.truth.events().back().t;
    if (!(outcome.t_end > 0.0))
      throw laws::InputError("measurement.t_end", "required when the log has no event after t = 0");
  } else {
    throw laws::InputError("measurement.t_end",
                           "required without a true event log (the master's horizon)");
  }
  if (!given) outcome.truth = simulateTruth(system, rq, outcome.t_end);
  phase("corrupting the log");
  outcome.corrupted = corruptEventLog(outcome.truth, rq.model, rq.seed, outcome.t_end);
  if (rq.out.empty()) return outcome;
  phase("writing");
  writeFileAtomically(measureSidePath(rq.out, ".truth.csv"), outcome.truth.toCsv());
  writeFileAtomically(measureSidePath(rq.out, ".record.csv"), recordCsv(outcome.corrupted));
  writeFileAtomically(rq.out, outcome.corrupted.measured.toCsv());
  return outcome;
}

}  // namespace impactkit::analysis
