#pragma once
/// \file
/// \brief What an event-driven run produces: trajectory samples (streamed to a sink), the
/// event log, the accumulation reports and the integrator's counters.

#include <Eigen/Core>
#include <atomic>
#include <functional>
#include <stdexcept>
#include <vector>

#include "impactkit/core/engine/accumulation.hpp"
#include "impactkit/core/integrators/cvode_integrator.hpp"
#include "impactkit/core/io/event_log.hpp"

namespace impactkit::core {

/// A run that cannot continue (event cap hit, a contact problem without solution, ...): the
/// message names the simulated time.
class SimulationError : public laws::NumericalError {
 public:
  using laws::NumericalError::NumericalError;
};

/// Where a sample was taken.
enum class SampleKind {
  Grid,         ///< on the uniform output grid
  BeforeEvent,  ///< at an event instant, before the jump (left limit)
  AfterEvent    ///< at an event instant, after the jump and the projection (right limit)
};

/// One sample of a run. Blocks that a run does not have are empty: q_m/u_m without a master,
/// q_s/u_s without a slave, e/v unless master and slave run together.
struct Sample {
  double t = 0.0;
  SampleKind kind = SampleKind::Grid;
  Eigen::VectorXd q_m, u_m;
  Eigen::VectorXd q_s, u_s;
  /// The error state e = q_m - q_s, v = u_m - u_s, integrated as state variables of its own
  /// (not formed as a difference), so that CVODE controls its error relative to its own size.
  /// In an observer run q_s, u_s are formed as q_m - e, u_m - v.
  Eigen::VectorXd e, v;
};

/// Called for every sample, in time order (a sample's vectors are valid during the call only).
using SampleSink = std::function<void(const Sample&)>;
/// Called at every grid sample with (t, events so far); the caller throttles its output.
using ProgressSink = std::function<void(double t, std::size_t events)>;

/// Called once for every entry of the run's event log, in log order, as soon as the engine has
/// resolved its event instant (streamed outputs: an interrupted or failed run keeps the events
/// it had). A slave-only run reports the entries of the given log as it applies them.
using EventSink = std::function<void(const Event&)>;

struct RunHooks {
  SampleSink on_sample;
  ProgressSink on_progress;
  EventSink on_event;
  /// Polled inside the integrator's long phases (CVODE's right-hand side, root and Jacobian
  /// callbacks: the first step of a large system is one CVode call of many steps), where no
  /// sample is emitted: once true the run throws core::RunStopped (cvode_integrator.hpp), the
  /// caller's samples so far stay valid. nullptr: only the caller's own hooks can stop a run.
  const std::atomic<bool>* stop = nullptr;
};

/// What the gate did beyond accepting or rejecting (GatingOptions::move, fill).
enum class GateAction {
  None,         ///< the measured impact applied at its measured instant (or rejected)
  Moved,        ///< applied at the slave's own crossing (t below); `gap` is the time moved
  Filled,       ///< no measured impact within the window: the slave's own impact at t
  MoveDropped,  ///< waited for a crossing that did not come within the window: not applied
};
[[nodiscard]] const char* toString(GateAction action);

/// One gate decision (one logged impact detection: contact and instant).
struct GateDecision {
  double t = 0.0;
  int contact = 0;
  double gap = 0.0;     ///< g_s,i(t), the slave's own gap at the measured instant
  double window = 0.0;  ///< the window it was held against (+inf during the warm-up)
  bool accepted = true;
  GateAction action = GateAction::None;
  double t_measured = 0.0;  ///< the measured instant (Moved, MoveDropped; t otherwise)
};

/// Slave bookkeeping (empty for a master-only run).
struct SlaveReport {
  long impacts = 0;               ///< slave impact instants (master impacts with chi = 1)
  long clutch_sticks = 0;         ///< times a one-way clutch got stuck (gamma_s,i reached 0)
  long inadmissible_impacts = 0;  ///< post-impact gamma_s,i < 0 on a chi = 1 contact (Newton)
  double first_inadmissible_t = -1.0;
  double worst_inadmissible_gamma = 0.0;  ///< most negative such gamma_s,i+
  /// The window gate's decisions (SlaveOptions::gating), in log order; empty without a gate.
  std::vector<GateDecision> gate;
  long gate_accepted = 0, gate_rejected = 0;
  long gate_reopened = 0;  ///< times the gate forgot V_hat after reopen_after rejections
  long gate_moved = 0, gate_filled = 0, gate_move_dropped = 0;  ///< GatingOptions::move, fill
};

struct SimulationResult {
  double t_end = 0.0;
  EventLog log;  ///< the master's events (or the replayed log for a slave-only run)
  std::vector<AccumulationRecord> accumulations;
  IntegratorStatistics cvode;
  SlaveReport slave;
  /// Largest |dq|_inf of the position projections at events (closed contacts back to g = 0):
  /// a measure of the constraint drift the integrator made.
  double max_position_projection = 0.0;
  double max_velocity_projection = 0.0;
  /// Gap crossings CVODE's sign test missed (the gap dipped below zero and came back within one
  /// step) and the guard root on gamma_i found.
  long grazing_recoveries = 0;
  Sample final_state;
};

}  // namespace impactkit::core
