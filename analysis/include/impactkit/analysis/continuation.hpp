#pragma once
/// \file
/// \brief Pseudo-arclength continuation of periodic orbits with impacts in one parameter, with
/// detection and location of their bifurcations (issue 19, docs/periodic.md "Continuation").
///
/// The unknowns are y = (x, p): x the orbit's state at the section t = 0 mod T (2f entries), p
/// the parameter (system_parameter.hpp). The branch is the curve G(x, p) = P_k(x; p) - x = 0
/// (poincare_map.hpp), of Jacobian J = [DP_k - I, dG/dp] (n x (n + 1), n = 2f): DP_k the
/// monodromy through the impacts, dG/dp = dP_k/dp by central differences of P_k in p (step
/// `parameter_step` max(1, |p|)). One step from a point y_j with unit tangent t_j (the null
/// vector of J, oriented as the previous one):
///  - predictor y = y_j + h t_j;
///  - corrector: Newton on the bordered system [G(y); t_j^T (y - y_pred)] = 0 with the matrix
///    [J; t_j^T] (full-pivot LU, never inverted), until |dy|_inf <= corrector_tolerance
///    max(1, |y|_inf);
///  - step-size control: h grows by `growth` after a corrector that needed at most
///    `fast_iterations`, is cut by `shrink` (and the step retried) after a failure (no
///    convergence within max_corrector_iterations, a singular bordered matrix, a map that is not
///    finite or not differentiable, a point farther than 2 h from y_j, a tangent turning by more
///    than acos(min_tangent_cosine)); h in [min_step, max_step]; below min_step the branch ends.
/// Test functions between consecutive points (docs/periodic.md, "Test functions"):
///  - period doubling (PD): det(DP_k + I) = prod (mu_i + 1) changes sign (a real multiplier
///    through -1);
///  - fold (LP): the tangent's p-component changes sign (the branch turns; a real multiplier
///    through +1: det(DP_k - I) changes sign too, and is reported in the point's detail);
///  - Neimark-Sacker (NS): prod_{i<j} (mu_i mu_j - 1) changes sign with a complex pair on the
///    unit circle (a real pair with mu_i mu_j = 1, a neutral saddle, is not reported);
///  - grazing: the orbit's event sequence (contact and kind of each event over the period)
///    changes, or an event is flagged grazing: a non-impacting flight's minimum gap or an
///    impact velocity has reached 0 (located by bisection on "same event sequence"); or the
///    corrector fails where the grazing measure is below grazing_measure_stop (an impacting
///    orbit approaching grazing: the map's derivatives grow like 1 / impact velocity). The
///    grazing point is then located as a regular root: the minimum gap on the grazing contact of
///    the orbit without that contact's impact (its stop moved out of reach; a contact with one
///    impact per period or none), smooth in p, is 0 there (TOMS 748 to location_tolerance),
///    checked on an impacting branch against the impacting orbits' velocity extrapolated to 0;
///    for a contact with several impacts, from the impacting side by extrapolation in the
///    measure (docs/periodic.md, "Grazing"). The branch STOPS at the grazing point: past it the
///    smooth branch would penetrate the stop (the simulated map follows another smooth piece); a
///    corrected orbit whose flight dips below a stop is rejected;
///  - an event-sequence change without grazing (no event's measure near 0): two impacts of
///    different contacts swapping order are simultaneous impacts (SI; the map stays continuous,
///    its derivative jumps; the branch goes on from the first orbit of the new sequence), any
///    other change is reported as such (seq) and ends the branch.
/// A sign change is located by the Illinois (regula falsi) iteration on the arclength s of the
/// step (each trial a corrector solve on the hyperplane t_j^T (y - y_j) = s), grazing by
/// bisection on "same event sequence", to |ds| <= location_tolerance (|dp| <= |ds|).

#include <Eigen/Core>
#include <functional>
#include <string>
#include <vector>

#include "impactkit/analysis/periodic_orbit.hpp"
#include "impactkit/analysis/system_parameter.hpp"
#include "impactkit/core/model/system_description.hpp"

namespace impactkit::analysis {

/// What happens at a point of a branch (branches.csv's `event` column).
/// SimultaneousImpacts: two impacts of different contacts coincide and swap order (no grazing:
/// the map stays continuous, its derivative jumps; the branch goes on). SequenceChange: the event
/// sequence changes in another way without grazing (the branch ends).
enum class ContinuationEvent {
  None,
  Start,
  End,
  PeriodDoubling,
  Fold,
  NeimarkSacker,
  Grazing,
  SimultaneousImpacts,
  SequenceChange
};

/// "", "start", "end", "PD", "LP", "NS", "graze", "SI", "seq".
[[nodiscard]] std::string eventLabel(ContinuationEvent event);

struct ContinuationPoint;

struct ContinuationOptions {
  /// The orbit's options: the map (period_multiple: k of the first branch; the tangent's
  /// options), grazing tolerances (of the tangent's flags), samples_per_period (the event
  /// sequence, the minimum gaps, the norm), real_tolerance, and the shooting of the first
  /// point (tolerance, max_iterations, ...).
  PeriodicOrbitOptions orbit;
  SystemParameter parameter;
  /// The branch starts at p = from and runs toward `to`; it ends at either bound.
  double from = 0.0, to = 1.0;
  /// Arclength steps in (x, p).
  double initial_step = 1e-2;
  double min_step = 1e-7;
  double max_step = 5e-2;
  /// h *= growth after a corrector with <= fast_iterations Newton steps; h *= shrink on a
  /// rejected step.
  double growth = 1.5;
  double shrink = 0.5;
  int fast_iterations = 3;
  int max_corrector_iterations = 8;
  /// The corrector has converged when |dy|_inf <= corrector_tolerance max(1, |y|_inf).
  double corrector_tolerance = 1e-11;
  /// A step is rejected when the new tangent t has t . t_j < min_tangent_cosine.
  double min_tangent_cosine = 0.9;
  /// dG/dp by central differences with the step parameter_step max(1, |p|).
  double parameter_step = 1e-6;
  /// Special points are located to |ds| <= location_tolerance (so |dp| <= it).
  double location_tolerance = 1e-10;
  int max_location_iterations = 80;
  /// A branch whose step falls below min_step at a point whose grazing measure is at most
  /// this ends there with a grazing event: an impact velocity or a flight's gap is about to
  /// reach 0 and the map's derivatives (growing like 1 / measure) stop the corrector.
  double grazing_measure_stop = 1e-4;
  /// Points per branch at most (regular points; located special points come on top).
  int max_points = 200;
  /// At each period doubling start the period-2k branch (from x* + switch_eps v on P_2k, v the
  /// eigenvector of the multiplier -1, |v|_2 = 1) up to period_multiple max_period_multiple,
  /// and at most max_branches branches in all.
  bool switch_branches = false;
  double switch_eps = 1e-3;
  int max_period_multiple = 16;
  int max_branches = 8;
  /// Called after each point is added (progress, writing as it goes, interrupts): returning
  /// false stops the continuation (ContinuationResult::interrupted). Empty: not called.
  std::function<bool(const ContinuationPoint&)> on_point;
};

/// Throws laws::InputError at "continuation.<member>" (and "periodic.", "poincare.",
/// "tangent.") unless usable.
void validateContinuationOptions(const ContinuationOptions& options);

struct ContinuationPoint {
  int branch = 0;  ///< 0-based, in the order the branches were started
  int index = 0;   ///< 0-based along its branch
  double parameter = 0.0;
  int period_multiple = 1;
  Eigen::VectorXd x;  ///< the state at t = 0 mod k T
  /// The orbit's RMS norm over its period, sqrt(1/(kT) int_0^kT |x(t)|_2^2 dt) (the same for
  /// every point of a period-k orbit, so a period-doubled branch leaves its parent continuously).
  double norm = 0.0;
  bool stable = false;                         ///< every |mu| < 1
  std::vector<FloquetMultiplier> multipliers;  ///< of DP_k, by decreasing modulus
  ContinuationEvent event = ContinuationEvent::None;
  std::string detail;       ///< for special points: what crossed, how it was located
  double arclength = 0.0;   ///< along its branch
  Eigen::VectorXd tangent;  ///< unit (dx/ds, dp/ds)
  int impacts = 0;          ///< impacts over the orbit's period
  /// The grazing measure: min over flights of min gap / gap scale and over impacts of
  /// |gamma-| / velocity scale (+infinity when neither exists).
  double grazing_measure = 0.0;
  int corrector_iterations = 0;
};

struct ContinuationBranch {
  int id = 0;
  int period_multiple = 1;
  int parent = -1;        ///< the branch it was switched from (-1: the first)
  int parent_point = -1;  ///< the PD point's index on the parent
  std::vector<ContinuationPoint> points;
  std::string stop_reason;
};

struct ContinuationResult {
  std::vector<ContinuationBranch> branches;
  bool interrupted = false;
  /// Every special point (PD, LP, NS, graze, SI, seq) of every branch, in the order found.
  [[nodiscard]] std::vector<ContinuationPoint> specialPoints() const;
};

/// \brief Continues the period-k orbit found by shooting from `guess` at p = from (with the
/// system `system` with its parameter set to `from`) toward `to`, switching branches at period
/// doublings when asked. Throws laws::InputError (options, parameter, guess) and
/// PeriodicOrbitError (the first orbit not found). A branch that cannot go on ends with its
/// reason in stop_reason (never an exception).
[[nodiscard]] ContinuationResult continuePeriodicOrbit(const core::SystemDescription& system,
                                                       const Eigen::VectorXd& guess,
                                                       const ContinuationOptions& options);

}  // namespace impactkit::analysis
