#pragma once
/// \file
/// \brief The impact-map section of a forced impact oscillator: the master's state at each
/// impact of one chosen contact i, P_I: (phi_n, x_n^-) -> (phi_{n+1}, x_{n+1}^-), where
/// phi = t mod T is the impact's phase in the forcing period T = 2 pi / omega, x^- = (q, u) the
/// state just before the jump (the left limit) and gamma_i^- = (W^T u + r'(t))_i < 0 the contact's
/// impact velocity (eq. 4). The section is g_i = 0 with gamma_i < 0, a surface transverse to the
/// flow away from grazing (gamma_i^- -> 0). docs/periodic.md, "The impact map".
///
/// The points come from a plain run of the master engine (core::simulateMaster, the exact
/// integrator by default): ImpactRecorder attaches to the run's hooks and pairs each Impact
/// event of the contact with the BeforeEvent sample of its instant.

#include <Eigen/Core>
#include <functional>
#include <vector>

#include "impactkit/core/engine/simulation_result.hpp"
#include "impactkit/core/integrators/integrator_options.hpp"
#include "impactkit/core/model/linear_lagrangian_system.hpp"

namespace impactkit::analysis {

/// One point of the impact section.
struct ImpactPoint {
  double t = 0.0;            ///< the impact instant
  double phase = 0.0;        ///< t mod T, in [0, T)
  double gamma_minus = 0.0;  ///< the contact's constraint velocity just before (< 0)
  double gamma_plus = 0.0;   ///< ... and just after the impact
  Eigen::VectorXd x;         ///< (q, u) just before the impact (2f entries)
};

/// t mod T in [0, T) (a t within 1e-12 T below a multiple of T counts as phase 0: the phase of
/// an instant the engine put at k T to round-off).
[[nodiscard]] double forcingPhase(double t, double period);

/// \brief Collects the impact points of one contact from a run: attach() chains its own sample
/// and event hooks before the ones already in `hooks` (which are still called).
class ImpactRecorder {
 public:
  using Sink = std::function<void(const ImpactPoint&)>;
  /// Throws laws::InputError at "impact_map.contact" unless 0 <= contact < system.contacts(),
  /// and at "impact_map.period" unless period is finite and > 0.
  ImpactRecorder(const core::LinearLagrangianSystem& system, int contact, double period, Sink sink);
  /// Installs the recorder in `hooks` (the recorder must outlive the run).
  void attach(core::RunHooks& hooks);
  /// Impacts of the contact seen so far.
  [[nodiscard]] long impacts() const { return impacts_; }

 private:
  const core::LinearLagrangianSystem* system_;
  int contact_;
  double period_;
  Sink sink_;
  double before_t_ = -1.0;
  Eigen::VectorXd before_x_;
  long impacts_ = 0;
};

struct ImpactSectionOptions {
  int contact = 0;  ///< the contact whose impacts define the section
  /// The master run (the exact integrator by default; dt_output is set to the horizon: no grid).
  core::SimulationOptions simulation = [] {
    core::SimulationOptions o;
    o.integrator.kind = core::IntegratorKind::Exact;
    return o;
  }();
  /// Relative tolerance of the forcing period's commensurability test (forcingFrequency).
  double frequency_tolerance = 1e-9;
};

/// The impact points of a master run from x0 = (q, u) at t = 0 to t_end whose instants lie in
/// (t_from, t_end], with T from analysis::forcingFrequency. Throws laws::InputError (options,
/// x0's size, an aperiodic system at "poincare.forcing") and what simulateMaster throws.
[[nodiscard]] std::vector<ImpactPoint> impactSection(const core::LinearLagrangianSystem& system,
                                                     const Eigen::VectorXd& x0, double t_from,
                                                     double t_end,
                                                     const ImpactSectionOptions& options = {});

}  // namespace impactkit::analysis
