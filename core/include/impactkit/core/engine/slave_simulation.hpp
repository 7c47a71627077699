#pragma once
/// \file
/// \brief The slave: a replica of the master with switched kinematic unilateral constraints
/// (eqs. 7, 26-27), driven only by the master's event log (chi(t), Definition 2).
///  - at every impact instant of the log: the slave's impact law on the contacts with chi = 1;
///  - while master contact i is closed (Close .. Open): a one-way clutch gamma_s,i >= 0, free
///    while gamma_s,i > 0, stuck with lambda_s,i >= 0 from the acceleration-level LCP once
///    gamma_s,i reaches 0, released when lambda_s,i reaches 0 or the master contact opens;
///    if gamma_s,i < 0 when chi_i switches on, the impact happens then;
///  - the slave's own gap is not constrained.

#include <optional>
#include <string>

#include "impactkit/core/engine/simulation_result.hpp"
#include "impactkit/core/integrators/integrator_options.hpp"
#include "impactkit/core/io/event_log.hpp"
#include "impactkit/core/model/linear_lagrangian_system.hpp"
#include "impactkit/laws/impact_law.hpp"

namespace impactkit::core {

/// The gated observer (docs/robustness.md, "The gated observer"): which measured impacts the
/// slave applies. None is the paper's observer (every logged impact applied, bit for bit).
enum class GatingKind {
  None,   ///< apply every logged impact (Section 7)
  Window  ///< apply a logged impact on contact i only if |g_s,i| <= window (below)
};

/// "none" | "window"; throws laws::InputError("slave_options.gating.kind") otherwise.
[[nodiscard]] GatingKind gatingKindFromString(const std::string& name);
[[nodiscard]] std::string toString(GatingKind kind);
/// "on" | "off" of GatingOptions::move / fill; throws laws::InputError(field) otherwise.
[[nodiscard]] bool gatingSwitchFromString(const std::string& value, const std::string& field);

/// The window gate. At a logged impact on contact i at t the slave's own gap g_s,i(t) is the
/// master's gap (0 at a true impact) minus W_i^T e, and |W_i^T e| <= sqrt(2 c_i V) with
/// c_i = W_i^T K^-1 W_i (eq. 47: 1/2 e^T K e <= V, Cauchy-Schwarz in the K metric). The slave
/// does not know V; it estimates it from its own residuals: every applied impact gives
/// rho^2 = g_s,i^2 / (2 c_i) <= V at that instant, and V_hat is the largest rho^2 of the last
/// `memory` applied impacts (any contact). The impact is applied iff
///     |g_s,i| <= ratio * sqrt(2 c_i V_hat) + floor,
/// and always during the first `memory` applied impacts (warm-up: no estimate yet). Rejected:
/// the impact and accumulation entries of that contact and instant are ignored by the slave
/// (close/open entries are not gated: persistent contact is a level, not a pulse). Needs K
/// positive definite (c_i > 0).
struct GatingOptions {
  GatingKind kind = GatingKind::None;
  double ratio = 10.0;  ///< W: window / residual scale (dimensionless, > 0)
  double floor = 0.0;   ///< absolute part of the window, in the gap's units (>= 0)
  int memory = 16;      ///< applied impacts in the residual estimate V_hat (>= 1)
  /// Consecutive rejected impacts after which the gate forgets V_hat and re-enters its warm-up
  /// (>= 0; 0: never). Without it the gate can lock itself out: a rejected true impact raises V
  /// by the master's impulse on the error (docs/robustness.md, "A missed impact"), while V_hat,
  /// fed only by accepted impacts, stays small, so every later true impact is rejected too.
  /// Isolated spurious impacts (between two true ones) never reach a streak of 2.
  int reopen_after = 2;
  /// Moved times and filled-in misses (docs/robustness.md, "Moved times and filled-in
  /// misses"): active only while the gate counts the slave as synchronised (out of its warm-up
  /// and V_hat <= sync_v) and only in a slave-only run driven by a measured log (simulateSlave;
  /// simulateObserver refuses them, slave_options.gating.move / .fill). The slave then watches
  /// its own gaps g_s,i (root functions of its exact or CVODE flow, decreasing through 0) on
  /// contacts whose clutch is off; tau_i = window_i / |gamma_s,i| is the window in time.
  /// move: an accepted measured impact of contact i is applied at the slave's own crossing of
  /// g_s,i = 0 when that crossing lies within tau_i of it (later: the measured impact waits for
  /// the crossing; earlier: the crossing takes the measured impact, read tau_i ahead in the log).
  bool move = false;
  /// fill: a crossing of g_s,i = 0 with no measured impact of contact i within tau_i before or
  /// after it gets the slave's impact at the crossing (a missed detection filled in).
  bool fill = false;
  /// V_hat (energy units of V, eq. 47) at or below which move and fill act (>= 0).
  double sync_v = 1e-6;
};

struct SlaveOptions {
  /// The slave's impact law; default: the system's (generalized Poisson in both examples).
  /// Newton is the negative control of Section 4.1: its post-impact velocities need not be
  /// admissible, which SlaveReport counts.
  std::optional<laws::ImpactLawKind> law;
  /// gamma_s,i+ < -inadmissible_tolerance * (velocity scale) counts as inadmissible.
  double inadmissible_tolerance = 1e-9;
  /// Which logged impacts the slave applies (default: all, the paper's observer). The exact and
  /// CVODE engines only; the time stepper refuses a gate (slave_options.gating.kind).
  GatingOptions gating;
};

/// Throws laws::InputError with a slave_options.gating.* field path for bad gate parameters or
/// a stiffness matrix that is not positive definite under a window gate.
void validateGating(const GatingOptions& gating, const LinearLagrangianSystem& system);

/// Master and slave together (the observer of Section 7). The master runs exactly as
/// simulateMaster runs it (same engine, nothing of the slave in its integrator), so its log and
/// samples are simulateMaster's bit for bit; the slave reads only the log. The error state
/// (e, v) = master - slave is integrated as a state of its own by a second engine that replays
/// the master's modes, jumps and samples (docs/simulation.md, "One master, whatever runs beside
/// it"). Samples: the master's (grid and event instants), not the slave's own clutch instants.
/// The time stepper (IntegratorKind::TimeStep) keeps master, slave and error state in one step
/// (its master does not depend on the slave either).
[[nodiscard]] SimulationResult simulateObserver(const LinearLagrangianSystem& system,
                                                const InitialState& master,
                                                const InitialState& slave, double t_end,
                                                const SimulationOptions& options = {},
                                                const SlaveOptions& slave_options = {},
                                                const RunHooks& hooks = {});

/// The slave alone, driven by a given event log (e.g. measured collision times): CVODE stop
/// times at every logged event.
[[nodiscard]] SimulationResult simulateSlave(const LinearLagrangianSystem& system,
                                             const EventLog& log, const InitialState& slave,
                                             double t_end, const SimulationOptions& options = {},
                                             const SlaveOptions& slave_options = {},
                                             const RunHooks& hooks = {});

}  // namespace impactkit::core
