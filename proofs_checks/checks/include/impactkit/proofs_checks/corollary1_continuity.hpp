#pragma once
/// \file
/// \brief Corollary 1 (continuous dependence on initial conditions of the slave, eqs. 24-28,
/// under a given chi) checked numerically, with the contrast the paper states after it: the
/// master with geometric unilateral constraints does not depend continuously (in the Lipschitz
/// sense used here) on its initial state near a grazing trajectory (ref. [45]).
///
/// (a) Slave part (the check's status). One master run (the system's master initial state)
/// yields the log chi(t). Pairs of slaves start at x0 and x0 + delta d (x0 the system's slave
/// initial state, or 0; d a random direction of unit energy norm |(e, v)|_E = sqrt(2 V) =
/// sqrt(|e|_K^2 + |v|_M^2)), for every delta in `deltas`. Theorem 1 makes V non-increasing, so
/// dist(t) <= dist(0) at every grid sample: checked up to `integration_slack` (the two slaves are
/// integrated separately and the distance is formed as a difference, so the integrator's error
/// enters as an absolute error). sup_t dist(t) / dist(0) <= 1 for every delta is continuity with
/// modulus delta (Weierstrass condition in the proof of Corollary 1).
///
/// (b) Master part (reported, not part of the status). A grazing initial state is built
/// deterministically: for contact i (the first one for which it works), at t* = T_w / 2 a state
/// with g_i = 0, gamma_i = 0 and the acceleration of g_i pointing away from the stop (a
/// tangential touch; q is shifted within g_i = 0 along the coupling direction P(-K M^-1 W e_i)
/// if needed), derived from the master's initial state by projection, is integrated backwards in
/// free flight (fixed-step RK4) to t = 0; it is accepted only if every gap stays open on the way.
/// The perturbation -M^-1 W e_i of q at t*, carried back by the homogeneous flow and normalised
/// to unit energy norm, is the direction that makes the master impact. The grazing run and the
/// run from it + delta * direction are compared at T = 2 t* for each delta in master_deltas. Near
/// a graze the impact velocity grows like sqrt(delta), so dist(T) / delta grows like delta^-1/2:
/// no Lipschitz dependence (the modulus Corollary 1 gives the slave), the flavour of ref. [45]
/// available with one contact (with several, corner impacts give outright jumps: part (c)).
/// The slaves from the same two states under the grazing run's chi keep dist <= delta.
/// If no contact admits such a state (e.g. the master starts in contact and the backward flow
/// enters a stop), the message says "not shown".
///
/// (c) Corner part (reported, not part of the status; systems with >= 2 contacts). For the pair
/// of contacts (i, j) with the largest normalised coupling |G_ij| / sqrt(G_ii G_jj) (G = W^T M^-1
/// W, eq. 19), a corner state is built at t* (a quarter of the shortest natural period, or 1/16
/// of it if a gap closes on the way back): g_i = g_j = 0 and gamma_i = -s sqrt(G_ii), gamma_j =
/// -s sqrt(G_jj) (both approaching; q and u projected from the master's initial state in the M
/// metric), integrated backwards in free flight to t = 0 (accepted if every gap stays open).
/// The perturbation M^-1 W_J G_JJ^-1 (e_i - e_j) of q at t* (g_i + 1, g_j - 1), carried back and
/// normalised to unit energy norm, gives two masters x_c +- delta d: one closes j first, the
/// other i first, O(delta) apart in time. Their energy distance at T = 2 t* is compared for
/// every delta in master_deltas. With coupled constraints the two orders give different
/// post-impact states (for a unit point mass between two walls with elastic Newton impacts,
/// R_i u vs R_j u), so the distance stays O(s) as delta -> 0: an outright jump. With
/// M-orthogonal constraints (G_ij = 0) the two impacts commute and the distance is O(delta).
/// The second gap at the first impact (~delta) must exceed SimulationOptions::gap_tolerance
/// (1e-10), or the engine treats the two impacts as simultaneous: deltas below ~1e-9 are not
/// meaningful. Double-mass example (G diagonal): dist(T) = 1.45 dist(0) for every delta.

#include <Eigen/Core>

#include <cstdint>
#include <optional>
#include <vector>

#include "impactkit/core/integrators/integrator_options.hpp"
#include "impactkit/core/io/event_log.hpp"
#include "impactkit/core/model/linear_lagrangian_system.hpp"
#include "impactkit/core/model/system_description.hpp"
#include "impactkit/proofs_checks/check_result.hpp"

namespace impactkit::proofs_checks {

/// The two slave solutions from `a` and `b` under one log: the energy-norm distance sqrt(2 V) at
/// every grid sample (t, dist).
struct SlavePairDistance {
  std::vector<double> t, dist;
  /// The error (q_a - q_b, u_a - u_b) at the last grid sample (empty without samples): Theorem 1's
  /// limit (e -> c, v -> 0) when A1 is broken.
  Eigen::VectorXd e_end, v_end;
  /// sup_t dist(t) / dist(0).
  [[nodiscard]] double maxRatio() const;
};

/// \brief Simulates the slaves from `a` and `b` under one switching signal `log` (the same chi for
/// both, as in Theorem 1 and Corollary 1) and compares them at every grid sample.
[[nodiscard]] SlavePairDistance slavePairDistance(const core::LinearLagrangianSystem& system,
                                                  const core::EventLog& log,
                                                  const core::InitialState& a,
                                                  const core::InitialState& b, double t_end,
                                                  const core::SimulationOptions& options);

/// A master trajectory through a corner of contacts i and j (part (c)), at t = 0.
struct CornerState {
  int i = -1, j = -1;
  double coupling = 0.0;      ///< G_ij / sqrt(G_ii G_jj)
  double t_corner = 0.0;      ///< t*: g_i = g_j = 0 there
  core::InitialState corner;  ///< the state at t* (unperturbed)
  core::InitialState x;       ///< the state at t = 0 (free flight back from t*)
  /// Unit energy-norm direction at t = 0: x + delta dir closes j first, x - delta dir i first.
  core::InitialState dir;
};

/// Builds a CornerState from a state at the corner (g_i = g_j = 0 at t_corner, both contacts
/// approaching) by free flight back to t = 0 (fixed-step RK4). Throws std::invalid_argument if
/// i == j, an index is out of range, the gaps at the corner are not 0 (to 1e-9 relative to |q|
/// + 1) or the constraint velocities not negative; returns nullopt if a gap closes on the way
/// back (the corner is not reached in free flight from t = 0).
[[nodiscard]] std::optional<CornerState> cornerThrough(const core::LinearLagrangianSystem& system,
                                                       int i, int j,
                                                       const core::InitialState& at_corner,
                                                       double t_corner);

/// The two orders through a corner: for each delta, the energy distance of the masters from
/// x - delta dir and x + delta dir at T, and which contact impacted first in each run.
struct CornerJump {
  std::vector<double> deltas;
  std::vector<double> dist0;                 ///< energy distance at t = 0 (2 delta)
  std::vector<double> distT;                 ///< energy distance at T
  std::vector<int> first_minus, first_plus;  ///< contact of the first impact (-1: none)
  double T = 0.0;
};

[[nodiscard]] CornerJump cornerJump(const core::LinearLagrangianSystem& system,
                                    const CornerState& corner, const std::vector<double>& deltas,
                                    double T, const core::SimulationOptions& options);

struct Corollary1Options {
  double t_end = 50.0;  ///< horizon of the master run that yields chi and of the slave pairs
  std::uint64_t seed = 1;
  int directions = 2;                         ///< random unit directions d per delta
  std::vector<double> deltas = {1e-4, 1e-6};  ///< slave pair distances at t = 0
  /// Absolute allowance on dist(t) - dist(0), relative to the energy norm of the base slave
  /// state scale (max(1, |x0|_E)): the two slaves are integrated independently with rtol 1e-12.
  double integration_slack = 1e-9;
  /// Master contrast: pair distances at t = 0.
  std::vector<double> master_deltas = {1e-4, 1e-6, 1e-8};
  /// Grazing window T_w (graze at T_w / 2, compared at T_w); 0 = automatic: half the longest
  /// undamped natural period.
  double graze_window = 0.0;
  /// The master contrast counts as shown when dist(T)/delta grows by this factor from the
  /// largest to the smallest master delta (a Lipschitz dependence keeps it bounded).
  double growth_factor = 10.0;
  /// Drive the slave pairs with this log instead of the master run's (e.g. a hand-built one).
  std::optional<core::EventLog> log;
  /// Base slave state x0 (default: the system's slave initial state, or zero).
  std::optional<core::InitialState> base;
  /// Whether to compute the master contrast (b) (and the corner part (c)).
  bool master_contrast = true;
  /// (c) approach speed s at the corner (gamma_k = -s sqrt(G_kk)); 0 = automatic: |u0|_M of
  /// the master's initial state, or 1 if it is 0.
  double corner_speed = 0.0;
  /// (c) the corner jump counts as shown when dist(T) at the smallest master delta exceeds this
  /// fraction of s (an O(1) jump); below it the order of the impacts did not matter.
  double corner_jump_fraction = 1e-3;
  /// Integration options of every run (rtol, atol tightened to 1e-12, 1e-14 by default here).
  core::SimulationOptions simulation = tightSimulation();

  [[nodiscard]] static core::SimulationOptions tightSimulation() {
    core::SimulationOptions s;
    s.integrator.rtol = 1e-12;
    s.integrator.atol = 1e-14;
    return s;
  }
};

/// The check `corollary1_continuity`. Pass iff (a) holds for every delta and direction; the
/// master contrast (b) is in the figures (master_ratio_delta_*, master_contrast_shown), the
/// corner part (c) too (corner_coupling, corner_dist_T_delta_*, corner_order_matters), and
/// both in the message.
[[nodiscard]] CheckResult checkCorollary1(const core::LinearLagrangianSystem& system,
                                          const Corollary1Options& options = {});

}  // namespace impactkit::proofs_checks
