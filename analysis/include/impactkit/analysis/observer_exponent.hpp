#pragma once
/// \file
/// \brief The observer's convergence exponent: the long-run exponential rate of the slave-master
/// error of the collision-time observer (Section 7), from one long run, by renormalisation.
///
/// The master runs once (core::simulateMaster, its log chi(t) and its states x_m at the grid
/// instants t_j = j * interval). At a renormalisation instant a (a grid instant at which no
/// contact of the master is closed; while one is, the segment runs on to the next free grid
/// instant) the slave is restarted at
///     x_s(a) = x_m(a) - delta * e_hat,   |e_hat|_E = 1,   delta = size * X,
/// and run alone (core::simulateSlave) to the next renormalisation instant b, driven by the
/// master's log over (a, b]; the error there is e(b) = x_m(b) - x_s(b), its log growth
/// log(|e(b)|_E / delta) is summed, and e_hat <- e(b) / |e(b)|_E. The norm is the energy norm of
/// eq. 47, |(e, v)|_E = sqrt(|v|_M^2 + |e|_K^2) = sqrt(2 V), and X the root mean square of the
/// master's |x_m|_E over the grid. The exponent is
///     lambda_obs = (sum of log growths after the transient) / (t_end - T_0),
/// the rate of |e|; V ~ |e|^2 decays at -2 lambda_obs, the quantity a Monte-Carlo study's "rate"
/// (-slope of log V) estimates. Its uncertainty is the standard error of the estimates over
/// `windows` consecutive windows, as for the spectrum (lyapunov_spectrum.hpp).
///
/// A segment is run on a copy of the system shifted in time by a (every harmonic of f(t) and of
/// r(t) gets phase + omega a, the log's instants - a), since the slave engine starts at t = 0; the
/// restart at a free instant needs no clutch state. Both runs use `simulation` (its integrator).

#include <Eigen/Core>
#include <atomic>
#include <cstddef>
#include <functional>
#include <limits>
#include <vector>

#include "impactkit/core/engine/slave_simulation.hpp"
#include "impactkit/core/integrators/integrator_options.hpp"
#include "impactkit/core/model/linear_lagrangian_system.hpp"

namespace impactkit::analysis {

/// The run's state after a whole number of segments: all a resume needs besides the master run
/// and its grid, which are recomputed (deterministically, bit for bit) from the same inputs.
/// Resumed from it, the run ends with the uninterrupted run's result to the last bit.
struct ObserverExponentProgress {
  std::size_t next_segment = 0;  ///< segments done (the index of the next one)
  Eigen::VectorXd e_hat;         ///< the error direction at the next segment's start
  double total = 0.0;            ///< the summed log growths
  double summed_time = 0.0;      ///< the duration they cover
  std::size_t segments = 0;      ///< segments summed
  std::vector<double> window_sums, window_start, window_end;  ///< per window (NaN: not begun)
  double smallest_growth = std::numeric_limits<double>::infinity();
  double longest_segment = 0.0;
};

/// Options; the field paths of its errors are `observer_exponent.<member>` (and t_end).
struct ObserverExponentOptions {
  double t_end = 0.0;
  double transient = 0.0;  ///< nothing is summed before it
  double interval = 1.0;   ///< the renormalisation grid (s, > 0)
  /// The error's size after each renormalisation, relative to the master's state scale X (in
  /// (0, 1e-2]): small enough that the error dynamics is in its linear regime, large enough
  /// against the integrators' tolerances (x_m - x_s is formed as a difference: with rtol 1e-10 a
  /// relative error size of 1e-6 keeps ~1e-4 relative accuracy of e).
  double size = 1e-6;
  int windows = 10;  ///< for the uncertainty (>= 2)
  core::SimulationOptions simulation;
  core::SlaveOptions slave;
  /// Polled between segments: a set flag stops the run (the result holds what was summed,
  /// complete = false).
  const std::atomic<bool>* stop = nullptr;
  /// (segments done, segments planned) after every segment.
  std::function<void(std::size_t, std::size_t)> on_progress;
  /// Called with the run's progress before the first segment, every `checkpoint_every`
  /// segments (0: never after the first) and when `stop` ends the run: what a checkpoint
  /// keeps.
  std::function<void(const ObserverExponentProgress&)> on_checkpoint;
  std::size_t checkpoint_every = 0;
  /// Continue from a checkpoint's progress (same system, master state and options; its
  /// next_segment must be within the run's segments, else laws::InputError at
  /// "observer_exponent.resume").
  const ObserverExponentProgress* resume = nullptr;
  void check() const;
};

struct ObserverExponentResult {
  double exponent = 0.0;        ///< lambda_obs (1/s): the rate of |e|_E (negative: contracting)
  double uncertainty = 0.0;     ///< standard error over the windows (NaN below 2 windows)
  double V_decay_rate = 0.0;    ///< -2 lambda_obs: the decay rate of V = |e|_E^2 / 2
  std::vector<double> windows;  ///< per-window lambda_obs
  std::vector<double> window_start, window_end;
  double state_scale = 0.0;      ///< X
  double error_size = 0.0;       ///< delta = size * X
  std::size_t segments = 0;      ///< segments summed
  double longest_segment = 0.0;  ///< (s): segments lengthen over the master's closed phases
  /// The smallest |e(b)|_E / delta over the segments: below ~1e-4 the error has shrunk towards
  /// the integrators' tolerance and its direction (and the estimate) loses accuracy.
  double smallest_growth = 0.0;
  std::size_t master_events = 0;
  bool complete = true;
};

/// Runs the master from `master` and the renormalised slave segments. Throws laws::InputError for
/// bad options, and what simulateMaster / simulateSlave throw.
[[nodiscard]] ObserverExponentResult observerExponent(const core::LinearLagrangianSystem& system,
                                                      const core::InitialState& master,
                                                      const ObserverExponentOptions& options);

/// The description shifted in time by a: f(t + a) and r(t + a) as the new f(t), r(t) (every
/// harmonic's phase + omega a). The initial states are left as they are.
[[nodiscard]] core::SystemDescription shiftedInTime(const core::SystemDescription& d, double a);

}  // namespace impactkit::analysis
