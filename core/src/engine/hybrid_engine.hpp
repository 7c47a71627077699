#pragma once
// Private to impactkit::core: the one event-driven engine behind simulateMaster,
// simulateObserver and simulateSlave. State layout of the CVODE vector y:
//   master only:        [q_m, u_m]
//   master + slave:     [q_m, u_m, e, v]     (e = q_m - q_s, v = u_m - u_s)
//   slave only (a log): [q_s, u_s]
// The observer runs two engines side by side (simulateObserver): the master alone, exactly as
// simulateMaster runs it, and a replay engine with [q_m', u_m', e, v] in which q_m', u_m' is a
// copy of the master integrated with the master's recorded modes and reset to the recorded
// master at every master event instant (MasterTrack), so that nothing of the slave feeds back
// into the master.
// Root functions: 2 per contact for the master (primary: g_i + offset when open, lambda_i when
// stuck; guard: gamma_i when open), 1 per contact for the slave (gamma_s,i + offset when the
// clutch is on and free, lambda_s,i when stuck).

#include <deque>
#include <exception>
#include <functional>
#include <map>
#include <memory>
#include <optional>

#include "engine/output_schedule.hpp"
#include "impactkit/core/engine/accumulation.hpp"
#include "impactkit/core/engine/simulation_result.hpp"
#include "impactkit/core/engine/slave_simulation.hpp"
#include "impactkit/core/integrators/cvode_integrator.hpp"
#include "impactkit/core/integrators/integrator_options.hpp"
#include "impactkit/core/integrators/mode_flow.hpp"
#include "impactkit/core/io/event_log.hpp"
#include "impactkit/core/model/contact_forces.hpp"
#include "impactkit/core/model/linear_lagrangian_system.hpp"
#include "impactkit/laws/impact_law.hpp"
#include "integrators/smooth_integrator.hpp"

namespace impactkit::core::detail {

/// One sample of the master (what a replay needs of it).
struct MasterSample {
  double t = 0.0;
  SampleKind kind = SampleKind::Grid;
  Eigen::VectorXd q, u;
};

/// The master of an observer run as the replay engine sees it: its samples from the replay's
/// current time on (in time order), its growing event log, and `extend`, which runs the master
/// until its latest sample is at or after a given time (or it has ended).
struct MasterTrack {
  std::deque<MasterSample> samples;
  const EventLog* log = nullptr;
  double t_known = 0.0;  // time of the latest master sample
  bool finished = false;
  /// The master's failure (thrown by extend's run of it): the replay goes on up to t_known, the
  /// last master sample, and then throws it, so that the output keeps what the master had.
  std::exception_ptr failure;
  std::function<void(double t)> extend;
};

/// What the master's event resolution did at one instant (resolveMaster), for the tangent
/// dynamics (core/src/tangent): the states before and after, the stuck sets, the roots that
/// fired, the closed and impacting sets, the law as applied (restitution 0 on cut contacts) and
/// its outcome.
struct MasterEventRecord {
  double t = 0.0;
  Eigen::VectorXd q_minus, u_minus, q_plus, u_plus;
  std::vector<bool> stuck_before, stuck_after;
  std::vector<int> gap_roots, lambda_roots;
  std::vector<int> closed;      // J: the impact's closed set (stuck, gap roots, g <= gap_tolerance)
  std::vector<int> impacting;   // I: closed contacts with gamma_i- < -tolerance
  std::vector<int> cut;         // contacts whose restitution the Zeno / small-rebound cut zeroed
  std::vector<int> candidates;  // P: closed with gamma = 0 after the impact
  laws::ImpactLaw law;          // as applied
  laws::ImpactOutcome outcome;  // empty unless impacting is non-empty
  Eigen::VectorXd gamma_minus;  // m
  double velocity_scale = 1.0;  // the run's velocity unit at the event
};

/// A consumer of the master's smooth phases and events (the tangent propagator). flowed(t):
/// the master has followed the flow of its current mode (the stuck set before the next event)
/// up to t; event(r): an event instant was resolved.
class MasterObserver {
 public:
  virtual ~MasterObserver() = default;
  virtual void flowed(double t) = 0;
  virtual void event(const MasterEventRecord& record) = 0;
};

struct EngineSetup {
  /// Start time of the run (0 for every run of simulateMaster / Observer / Slave). A run with
  /// t0 != 0 is driven by beginUnscheduled / advanceToward (no output schedule).
  double t0 = 0.0;
  MasterObserver* observer = nullptr;  // master-only runs
  std::optional<InitialState> master;
  std::optional<InitialState> slave;
  const EventLog* external_log = nullptr;  // slave-only runs
  MasterTrack* track = nullptr;            // master + slave: the replay engine of an observer
  SlaveOptions slave_options;
};

class HybridEngine {
 public:
  HybridEngine(const LinearLagrangianSystem& system, const SimulationOptions& options,
               EngineSetup setup);
  SimulationResult run(double t_end, const RunHooks& hooks);
  /// run() in pieces: begin, then step() until it returns false, then finish().
  void begin(double t_end, const RunHooks& hooks);
  bool step();
  SimulationResult finish();
  /// A run without an output schedule (or samples): begin at setup.t0, then advanceToward(t)
  /// as often as needed; advanceToward stops at t (returns true) or after an event instant
  /// (returns false, time() is the instant). The engine and its event resolution are the ones
  /// run() uses.
  void beginUnscheduled(const RunHooks& hooks);
  bool advanceToward(double target);
  [[nodiscard]] double time() const { return t_; }
  [[nodiscard]] const Eigen::VectorXd& engineState() const { return y_; }
  [[nodiscard]] const std::vector<bool>& masterStuck() const { return master_stuck_; }
  /// The run's event log so far (the master's for a replay engine).
  [[nodiscard]] const EventLog& eventLog() const {
    return replay_ ? *setup_.track->log : result_.log;
  }

 private:
  // --- state access -------------------------------------------------------------------------
  [[nodiscard]] bool joint() const { return has_master_ && has_slave_; }
  void slaveState(const Eigen::Ref<const Eigen::VectorXd>& y, Eigen::VectorXd& q_s,
                  Eigen::VectorXd& u_s) const;
  void changeMasterPosition(const Eigen::VectorXd& dq);
  void changeMasterVelocity(const Eigen::VectorXd& du);
  void changeSlaveVelocity(const Eigen::VectorXd& du);

  // --- smooth phase -------------------------------------------------------------------------
  void evaluate(double t, const Eigen::Ref<const Eigen::VectorXd>& y);
  void rhs(double t, const Eigen::Ref<const Eigen::VectorXd>& y, Eigen::Ref<Eigen::VectorXd> ydot);
  void roots(double t, const Eigen::Ref<const Eigen::VectorXd>& y, Eigen::Ref<Eigen::VectorXd> r);
  void startPhase();
  /// Some root function is exactly 0 at (t_, y_) (see the Root branch of run()).
  bool anyRootExactlyZero();
  /// Exact integrator: the linear dynamics of the whole engine state in the current mode, in
  /// the augmented state Z = (y, 1, cos_k, sin_k ...) (harmonics as in ModeFlow), and the root
  /// functions as rows over Z (without the slave's phase-dependent root offset). Cached per
  /// mode key (master stuck set, slave stuck set, slave clutches).
  /// A phase of the exact flow: its mode (A and e^{A h} depend on the stuck sets only, so the
  /// mode is shared by every clutch pattern: exact_flows_ owns it) and its root rows.
  struct ExactPhaseModel {
    const LinearMode* mode = nullptr;
    Eigen::MatrixXd roots;
  };
  const ExactPhaseModel& exactPhase();
  /// CVODE: the Jacobian of rhs() over the state y for the current stuck sets (constant over a
  /// phase: the right-hand side is affine in y). Per run x = (q, u) of a stuck set S:
  /// [[0, I], [P M^-1 (-K), P M^-1 (-C)]], P = I - M^-1 W_S G_SS^-1 W_S^T (the bilateral forces
  /// of StuckContactForces); a joint state (x_m, x_m - x_s) has [[J_m, 0], [J_m - J_s, J_s]]
  /// (the generator exactPhase() builds, without the harmonic tail). Cached per stuck sets.
  const Eigen::MatrixXd& cvodeJacobian();
  /// The 2f x 2f block of one run with stuck set `stuck` (above).
  [[nodiscard]] Eigen::MatrixXd runJacobian(const std::vector<bool>& stuck);

  // --- event resolution (event_resolution.cpp) -----------------------------------------------
  /// The roots the integrator stopped at: true if something changed (then a new phase starts).
  bool handleRoots();
  void refineGapCrossing(const std::vector<int>& contacts);
  void resolveMaster(const std::vector<int>& gap_roots, const std::vector<int>& lambda_roots);
  void applyLogEntries(std::size_t first, std::size_t last, const std::vector<int>& released);
  void resolveSlaveClutches(const std::vector<int>& released);
  [[nodiscard]] Eigen::VectorXd freeAcceleration(const Eigen::VectorXd& q,
                                                 const Eigen::VectorXd& u) const;
  // --- events: counting and output ----------------------------------------------------------
  void countEvent();
  void emit(SampleKind kind);
  // --- replay of a recorded master (observer) -------------------------------------------------
  void replayStart();
  void replayStopTime(double target);
  void replayInstant();
  void emitReplay(const MasterSample& m);
  [[nodiscard]] std::string at() const;

  const LinearLagrangianSystem& sys_;
  SimulationOptions opt_;
  EngineSetup setup_;
  int f_ = 0, contacts_ = 0;  // degrees of freedom f, contacts (m in the paper)
  bool has_master_ = false, has_slave_ = false;
  bool replay_ = false;  // the master is replayed from setup_.track (no master roots)
  int master_roots_ = 0, slave_root0_ = 0, nroots_ = 0;
  laws::ImpactLaw slave_law_;

  Eigen::VectorXd y_;
  double t_ = 0.0;
  double phase_start_ = 0.0;
  std::unique_ptr<SmoothIntegrator> integ_;
  ExactSmoothIntegrator* exact_ = nullptr;  // integ_ when the exact integrator runs
  std::optional<ModeFlow> tail_flow_;       // the harmonic tail of Z at a given time
  std::map<std::vector<bool>, ExactPhaseModel> exact_modes_;  // key: stuck sets and clutches
  std::map<std::vector<bool>, LinearMode> exact_flows_;       // key: master and slave stuck sets
  std::map<std::vector<bool>, Eigen::MatrixXd> cvode_jacobians_;  // key: as exact_flows_
  Eigen::MatrixXd minv_kc_;  // M^-1 [-K, -C], f x 2f (the first cvodeJacobian)

  // master contact state
  std::vector<bool> master_stuck_;
  StuckContactForces master_forces_;
  double master_v_scale_ = 0.0;  // velocity scale of the run (Zeno threshold)
  ImpactSequenceTracker sequences_;
  // slave contact state
  std::vector<bool> slave_clutch_, slave_stuck_;
  StuckContactForces slave_forces_;
  double slave_v_scale_ = 0.0;
  double slave_root_offset_ = 0.0;
  std::size_t log_cursor_ = 0;
  // the window gate (SlaveOptions::gating): c_i = W_i^T K^-1 W_i and the residual estimates
  // rho^2 of the last applied impacts
  bool gated_ = false;
  Eigen::VectorXd gate_c_;
  std::deque<double> gate_rho2_;
  int gate_streak_ = 0;  // consecutive rejected impacts (GatingOptions::reopen_after)
  /// The contacts whose logged impacts of entries [first, last) the gate rejects (recorded).
  std::vector<bool> gateInstant(std::size_t first, std::size_t last);
  // Moved times and filled-in misses (GatingOptions::move, fill; slave-only runs): one root per
  // contact on the slave's own gap g_s,i (rows gap_root0_ ..), active while gate_sync_.
  bool gap_roots_ = false;
  bool gate_sync_ = false;  // out of the warm-up and V_hat <= sync_v
  int gap_root0_ = 0;
  std::vector<bool> consumed_;            // log entries a move applied early (skipped later)
  std::vector<double> pending_deadline_;  // a measured impact waiting for its crossing (NaN: none)
  std::vector<double> pending_measured_;  // its measured instant
  std::vector<double> last_applied_;      // the slave's latest impact instant per contact
  Eigen::VectorXd gate_window_now_;       // the windows of the latest gate instant
  [[nodiscard]] double gateVhat() const;
  [[nodiscard]] double gateWindow(int contact) const;
  void updateGateSync();
  /// The slave's own crossings g_s,i = 0 (gap roots): moves and fills. True if it acted.
  bool slaveCrossings(const std::vector<int>& contacts);
  /// The slave's impact law on the set `contacts` (law `law`) at t_, from its current state.
  void slaveImpact(const laws::ContactSet& contacts, const laws::ImpactLaw& law);
  // Passes the new log entries to hooks_.on_event (the master's log as it grows; for a
  // slave-only run, the given log up to log_cursor_).
  EventPublisher events_;
  void publishEvents();

  // work vectors of the right-hand side (no allocation in the hot path)
  Eigen::VectorXd root_work_, F_, a_m_, lambda_m_, q_s_, u_s_, a_s_, lambda_s_, r0_, r1_, fv_, ev_,
      dl_;

  SimulationResult result_;
  RunHooks hooks_;
  std::deque<double> recent_events_;
  Sample sample_;
  // the run loop (begin/step/finish)
  OutputSchedule schedule_;
  void progress();
  void start(const RunHooks& hooks);
  void notifyFlowed() {
    if (setup_.observer != nullptr) setup_.observer->flowed(t_);
  }
};

}  // namespace impactkit::core::detail
