#include "impactkit/analysis/impact_map.hpp"

#include <cmath>
#include <numbers>
#include <string>
#include <utility>

#include "impactkit/analysis/poincare_map.hpp"
#include "impactkit/core/engine/master_simulation.hpp"
#include "impactkit/laws/errors.hpp"

namespace impactkit::analysis {

double forcingPhase(double t, double period) {
  double phi = t - period * std::floor(t / period);
  if (phi >= period * (1.0 - 1e-12) || phi < 0.0) phi = 0.0;
  return phi;
}

ImpactRecorder::ImpactRecorder(const core::LinearLagrangianSystem& system, int contact,
                               double period, Sink sink)
    : system_(&system), contact_(contact), period_(period), sink_(std::move(sink)) {
  if (contact < 0 || contact >= system.contacts())
    throw laws::InputError("impact_map.contact", "contact " + std::to_string(contact) +
                                                     " does not exist (the system has " +
                                                     std::to_string(system.contacts()) +
                                                     " contacts, 0-based)");
  if (!std::isfinite(period) || !(period > 0.0))
    throw laws::InputError("impact_map.period", "must be a finite number > 0");
}

void ImpactRecorder::attach(core::RunHooks& hooks) {
  const int f = system_->dofs();
  core::SampleSink next_sample = hooks.on_sample;
  hooks.on_sample = [this, f, next_sample](const core::Sample& s) {
    if (s.kind == core::SampleKind::BeforeEvent) {
      before_t_ = s.t;
      before_x_.resize(2 * f);
      before_x_ << s.q_m, s.u_m;
    }
    if (next_sample) next_sample(s);
  };
  core::EventSink next_event = hooks.on_event;
  hooks.on_event = [this, next_event](const core::Event& e) {
    // The engine emits the BeforeEvent sample of an instant, resolves it, then publishes its
    // events: the last BeforeEvent sample is the left limit of this event's instant.
    if (e.kind == core::EventKind::Impact && e.contact == contact_ && e.t == before_t_) {
      ImpactPoint p;
      p.t = e.t;
      p.phase = forcingPhase(e.t, period_);
      p.gamma_minus = e.gamma_minus;
      p.gamma_plus = e.gamma_plus;
      p.x = before_x_;
      ++impacts_;
      if (sink_) sink_(p);
    }
    if (next_event) next_event(e);
  };
}

std::vector<ImpactPoint> impactSection(const core::LinearLagrangianSystem& system,
                                       const Eigen::VectorXd& x0, double t_from, double t_end,
                                       const ImpactSectionOptions& options) {
  const int f = system.dofs();
  if (x0.size() != 2 * f)
    throw laws::InputError("impact_map.x0", "has " + std::to_string(x0.size()) +
                                                " entries, expected " + std::to_string(2 * f) +
                                                " (q, u)");
  if (!std::isfinite(t_end) || !(t_end > 0.0))
    throw laws::InputError("impact_map.t_end", "must be a finite number > 0");
  if (!std::isfinite(t_from) || t_from < 0.0 || t_from >= t_end)
    throw laws::InputError("impact_map.t_from", "must be in [0, t_end)");
  const double period =
      2.0 * std::numbers::pi / forcingFrequency(system, options.frequency_tolerance);
  std::vector<ImpactPoint> points;
  ImpactRecorder recorder(system, options.contact, period, [&](const ImpactPoint& p) {
    if (p.t > t_from) points.push_back(p);
  });
  core::RunHooks hooks;
  recorder.attach(hooks);
  core::SimulationOptions o = options.simulation;
  o.dt_output = t_end;
  (void)core::simulateMaster(system, core::InitialState{x0.head(f), x0.tail(f)}, t_end, o, hooks);
  return points;
}

}  // namespace impactkit::analysis
