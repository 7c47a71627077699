#include "impactkit/analysis/run_setup.hpp"

#include <cmath>

#include "impactkit/analysis/measurement_model.hpp"
#include "impactkit/core/model/validation.hpp"

namespace impactkit::analysis {

void checkRunOptions(double t_end, const IntegratorNames& names, core::SimulationOptions& options) {
  if (!std::isfinite(t_end) || !(t_end > 0.0))
    throw laws::InputError("t_end", "must be a finite number > 0");
  options.integrator.method = core::integrationMethodFromString(names.method, "integrator.method");
  options.integrator.kind = core::integratorKindFromString(names.kind, "integrator.kind");
  options.integrator.time_stepping.scheme =
      core::timeSteppingSchemeFromString(names.scheme, "integrator.time_stepping.scheme");
  core::validateSimulationOptions(options);
}

RunRequest simulateRequest(const core::LinearLagrangianSystem& system, double t_end,
                           const core::SimulationOptions& options) {
  if (!system.description().master)
    throw laws::InputError("master",
                           "the system has no master initial state (master.q0, master.u0)");
  RunRequest rq;
  rq.mode = RunMode::Simulate;
  rq.master = system.description().master;
  rq.t_end = t_end;
  rq.options = options;
  return rq;
}

core::GatingOptions gatingOptions(core::GatingKind kind, const GateSettings& settings) {
  core::GatingOptions gate;
  gate.kind = kind;
  gate.ratio = settings.window;
  gate.floor = settings.floor;
  gate.memory = settings.memory;
  gate.reopen_after = settings.reopen;
  gate.move = core::gatingSwitchFromString(settings.move, "slave_options.gating.move");
  gate.fill = core::gatingSwitchFromString(settings.fill, "slave_options.gating.fill");
  gate.sync_v = settings.sync_v;
  return gate;
}

RunRequest observeRequest(const core::LinearLagrangianSystem& system, ObserveSetup& setup,
                          double t_end, const core::SimulationOptions& options) {
  const auto& d = system.description();
  const int f = system.dofs();
  RunRequest rq;
  rq.mode = setup.events ? RunMode::ObserveLog : RunMode::Observe;
  rq.slave_options.law = setup.slave_law;
  rq.slave_options.gating = setup.gating;
  core::validateGating(rq.slave_options.gating, system);
  // D's own check (analysis::compensateLatency's, on an empty log) before the pairing with a log.
  (void)compensateLatency(core::EventLog(system.contacts()), setup.latency_compensation);
  if ((setup.gating.move || setup.gating.fill) && !setup.events)
    throw laws::InputError(
        setup.gating.move ? "slave_options.gating.move" : "slave_options.gating.fill",
        "needs a measured event log to replay (moved times and filled-in "
        "misses act on a measured log)");
  if (setup.latency_compensation != 0.0 && !setup.events)
    throw laws::InputError("measurement.latency_compensation",
                           "needs a measured event log to replay (it shifts a measured log)");
  core::InitialState slave;
  if (d.slave) slave = *d.slave;
  if (setup.slave_q0) slave.q0 = *setup.slave_q0;
  if (setup.slave_u0) slave.u0 = *setup.slave_u0;
  if (slave.q0.size() == 0 && slave.u0.size() == 0)
    throw laws::InputError("slave.q0, slave.u0", "the system has no slave initial state: give one");
  if (slave.q0.size() == 0) slave.q0 = Eigen::VectorXd::Zero(f);
  if (slave.u0.size() == 0) slave.u0 = Eigen::VectorXd::Zero(f);
  // The slave as given: dimensions, finite energies and, against the master, a finite V0
  // (eq. 47), by core::validate's rules for a system file's slave (the front end's slave bypasses
  // the file's validation). The file's own slave passed them when it was loaded, so a
  // ValidationError on slave.q0 or slave.u0 is the given one's.
  {
    core::SystemDescription given = d;
    given.slave = slave;
    if (rq.mode == RunMode::ObserveLog) given.master.reset();  // no V to compute
    core::validate(given);
  }
  rq.slave = slave;
  if (rq.mode == RunMode::ObserveLog) {
    setup.events = compensateLatency(*setup.events, setup.latency_compensation);
    rq.latency_compensation = setup.latency_compensation;
    rq.log = &*setup.events;
  } else {
    if (!d.master)
      throw laws::InputError("master",
                             "the system has no master initial state (master.q0, master.u0); "
                             "replay an event log instead");
    rq.master = d.master;
  }
  rq.t_end = t_end;
  rq.options = options;
  return rq;
}

}  // namespace impactkit::analysis
