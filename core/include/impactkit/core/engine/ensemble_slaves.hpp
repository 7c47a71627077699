#pragma once
/// \file
/// \brief EnsembleSlaves: N slaves (eqs. 7, 26-27) driven by one master event log chi(t)
/// (Definition 2) advanced together, segment by segment, with the incremental energy V of the
/// error (eq. 47; non-increasing by Theorem 1) evaluated only where it is needed.
///
/// Between two instants of the plan (log instants, master event instants, requested instants,
/// t_end) every slave whose clutches are all off follows the same free flow (eq. 2): one
/// transition e^{A dt} of the augmented state z = (q, u, 1, cos, sin ...) (ModeFlow) per
/// segment, shared by all slaves, applied to the 2f x N block as X <- T_xx X + T_xh h(t_a). At a
/// log instant, the slave impact law (eqs. 12-14, the Zeno cut of an Accumulation entry as
/// restitution 0) on the contacts with chi = 1 for every column; during persistent contact of the
/// master (Close .. Open: the one-way clutches of eq. 27) each column runs the per-trial exact
/// path of simulateSlave (ExactIntegrator on its own stuck set, with clutch stick and release
/// roots). The synchronisation time is the exact crossing of V = tol V0 found in its segment from
/// the closed-form V(tau). docs/simulation.md, "Observer ensembles".

#include <Eigen/Core>
#include <memory>
#include <string>
#include <vector>

#include "impactkit/core/engine/slave_simulation.hpp"
#include "impactkit/core/integrators/integrator_options.hpp"
#include "impactkit/core/io/event_log.hpp"
#include "impactkit/core/model/linear_lagrangian_system.hpp"

namespace impactkit::core {

/// The master as an ensemble needs it: its own event log (which gives its mode, the closed set,
/// between its events) and its state right after t = 0 and after every one of its event instants
/// (right limits). Between two such instants the master's state is its mode's exact flow.
struct EnsembleMaster {
  struct Knot {
    double t = 0.0;
    Eigen::VectorXd q, u;
  };
  EventLog log;             ///< the master's own events (its modes)
  std::vector<Knot> knots;  ///< t = 0 first, then every master event instant, increasing
};

/// Runs the master once (simulateMaster with `options`, any integrator) and records its log and
/// knots. Throws what simulateMaster throws.
[[nodiscard]] EnsembleMaster recordEnsembleMaster(const LinearLagrangianSystem& system,
                                                  const InitialState& master, double t_end,
                                                  const SimulationOptions& options = {});

/// Options of an ensemble run.
struct EnsembleOptions {
  /// Instants at which V is wanted for every slave (sorted, in [0, t_end]); at an instant that
  /// coincides with a log instant V is the right limit (as the per-trial samples).
  std::vector<double> requested_times;
  /// Synchronised: V <= sync_tolerance * V0 from the sync time on (the Monte-Carlo's --sync-tol).
  double sync_tolerance = 1e-8;
  /// Points with V <= rate_floor * V0 are left out of the decay-rate fit.
  double rate_floor = 1e-14;
  /// Also keep V just before and just after every log instant, per slave (memory: 2 x instants
  /// doubles per slave).
  bool record_event_energy = false;
  /// Impacts column by column through applyImpactLaw instead of the batched closed forms of
  /// laws::BatchedImpact on closed sets of one or two contacts (for comparison).
  bool per_column_impacts = false;
  SlaveOptions slave;
  /// The tolerances of the per-trial engine (contact_velocity_tolerance, force_tolerance, lcp,
  /// integrator.max_step for the clutch root search). The integrator kind is not used.
  SimulationOptions simulation;
};

/// Least squares of log V = a + b t (the decay rate is -b).
struct EnergyRateFit {
  double n = 0, st = 0, sy = 0, stt = 0, sty = 0;
  void add(double t, double y) {
    n += 1;
    st += t;
    sy += y;
    stt += t * t;
    sty += t * y;
  }
  [[nodiscard]] double slope() const { return (n * sty - st * sy) / (n * stt - st * st); }
};

/// One slave's result.
struct EnsembleSlaveResult {
  double V0 = 0.0;           ///< V at t = 0 (after the log's entries at t <= 0)
  std::vector<double> V_at;  ///< V at each requested instant (NaN past a failure)
  double V_end = 0.0;        ///< V at t_end (or at the failure)
  /// The exact time t* after which V <= tol V0 holds to the end (V is non-increasing within a
  /// segment, so the last crossing of tol V0 from above, bisected on the closed-form V(tau));
  /// 0 if V never exceeded tol V0; NaN if V_end > tol V0. The Monte-Carlo's grid definition
  /// ("the first grid time k dt after which V <= tol V0 holds") is floor(t*/dt) dt + dt for
  /// t* > 0 whenever V stays below tol V0 after t* (Poisson slaves: always).
  double sync_time = 0.0;
  /// Least squares of log V over the requested instants with V > rate_floor V0: over all of
  /// them and over those with t >= t_end / 2 (an instant that is also a log instant: the right
  /// limit).
  EnergyRateFit fit_all, fit_late;
  /// -slope of fit_late if it has >= 10 points, else of fit_all if it has, else NaN.
  [[nodiscard]] double rate() const;
  /// The largest increase of V between consecutive evaluations (plan instants, left and right
  /// limits, clutch instants) and where it ended.
  double max_V_increase = 0.0, max_V_increase_t = 0.0;
  /// As SlaveReport: impacts, clutch sticks, inadmissible post-impact velocities (Newton).
  SlaveReport report;
  /// V just before / after every log instant (EnsembleOptions::record_event_energy).
  std::vector<double> V_before_event, V_after_event;
  /// Empty, or why this slave stopped (an LCP failure, a non-finite V, ...) with the time; the
  /// fields above hold what it had up to then. Other slaves are not affected.
  std::string error;
};

/// The ensemble of one master: the plan (instants, master states, shared free-flow
/// transitions) is built once by the constructor and is read-only afterwards, so run() may be
/// called concurrently on different column blocks; each column's result does not depend on the
/// block it is in (products are evaluated column by column in a fixed order).
class EnsembleSlaves {
 public:
  /// `log`: the chi(t) the slaves see (the master's log, or a modified one, e.g.
  /// heldClosedFrom). Throws std::invalid_argument for inconsistent input (sizes, unsorted
  /// requested instants, a log of another contact count, the time stepper's options).
  EnsembleSlaves(const LinearLagrangianSystem& system, const EnsembleMaster& master,
                 const EventLog& log, double t_end, EnsembleOptions options = {});
  ~EnsembleSlaves();
  EnsembleSlaves(EnsembleSlaves&&) noexcept;
  EnsembleSlaves& operator=(EnsembleSlaves&&) noexcept;

  /// Advances the slaves whose initial states are the columns of x0 (2f rows: q on top, u
  /// below) to t_end; one result per column. A failing column is reported in its result, never
  /// thrown.
  [[nodiscard]] std::vector<EnsembleSlaveResult> run(
      const Eigen::Ref<const Eigen::MatrixXd>& x0) const;

  /// The distinct log instants in (0, t_end] (the instants of V_before_event / V_after_event).
  [[nodiscard]] const std::vector<double>& logInstants() const;
  /// Number of segments of the plan (instants after t = 0).
  [[nodiscard]] std::size_t segments() const;
  [[nodiscard]] double tEnd() const;

 private:
  struct Plan;
  std::unique_ptr<const Plan> plan_;
};

}  // namespace impactkit::core
