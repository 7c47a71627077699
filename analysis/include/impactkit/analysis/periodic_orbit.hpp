#pragma once
/// \file
/// \brief Periodic orbits by Newton shooting: a fixed point of the stroboscopic map,
/// F(x) = P_k(x) - x = 0, Newton steps (DP_k(x) - I) dx = -F(x) with the monodromy matrix
/// DP_k = Phi(k T, 0) through the impacts (factorized by full-pivot LU, never inverted),
/// globalised by a backtracking (Armijo) line search on |F|^2; the orbit's impacts, minimum
/// gaps and Floquet multipliers (eigenvalues of the monodromy). docs/periodic.md.

#include <Eigen/Core>
#include <complex>
#include <functional>
#include <string>
#include <vector>

#include "impactkit/analysis/poincare_map.hpp"
#include "impactkit/core/io/event_log.hpp"
#include "impactkit/laws/errors.hpp"

namespace impactkit::analysis {

/// The default convergence tolerance of the shooting (in the state, relative to max(1, |x|)).
inline constexpr double kPeriodicStateTolerance = 1e-12;

/// One Newton iteration: |F|_inf at the iterate, the full step's |dx|_inf and the line
/// search's lambda (0 for the last, converged, iterate).
struct NewtonIterate {
  int iteration = 0;
  double residual = 0.0;
  double step = 0.0;
  double lambda = 0.0;
};

struct PeriodicOrbitOptions {
  PoincareMapOptions map;
  /// Converged when a full Newton step has |dx|_inf <= tolerance * max(1, |x|_inf): Newton's
  /// error after that step is O(|dx|^2), far below it.
  double tolerance = kPeriodicStateTolerance;
  /// Newton iterations (each one evaluation of P_k with its tangent, plus the line search's
  /// plain evaluations of P_k).
  int max_iterations = 40;
  /// Armijo constant c of the line search: a step lambda dx is accepted when
  /// |F(x + lambda dx)|^2 <= (1 - 2 c lambda) |F(x)|^2.
  double armijo = 1e-4;
  /// The line search halves lambda down to this; below it Newton has failed.
  double min_step_fraction = 1.0 / 1024.0;
  /// A flight's interior gap minimum (a contact not impacting there) with g_min <=
  /// grazing_gap_tolerance * (the largest |g| over the period) is a grazing orbit: refused.
  double grazing_gap_tolerance = 1e-6;
  /// An impact with |gamma-| <= grazing_velocity_tolerance * (the largest |gamma| over the
  /// period) is a grazing impact: refused.
  double grazing_velocity_tolerance = 1e-6;
  /// Grid samples per forcing period of the orbit (orbit.csv, the minimum gaps: a gap minimum
  /// between samples is refined by the parabola through its three neighbours).
  int samples_per_period = 1000;
  /// |Im mu| <= real_tolerance * max(1, |mu|): the multiplier is real.
  double real_tolerance = 1e-10;
  /// Called after each Newton iteration (progress, interrupts): returning false stops the
  /// shooting with PeriodicFailure::Interrupted. Empty: not called.
  std::function<bool(const NewtonIterate&)> on_iterate;
};

/// Throws laws::InputError at "periodic.<member>" (and "poincare." / "tangent.").
void validatePeriodicOrbitOptions(const PeriodicOrbitOptions& options);

/// One event of the orbit over its k periods (t in [0, k T]).
struct OrbitEvent {
  double t = 0.0;
  int contact = 0;
  core::EventKind kind = core::EventKind::Impact;
  double gamma_minus = 0.0, gamma_plus = 0.0;
};

/// A Floquet multiplier and where it lies.
struct FloquetMultiplier {
  std::complex<double> mu;
  double modulus = 0.0;
  double argument = 0.0;  ///< arg mu in (-pi, pi]
  bool real = false;      ///< |Im mu| <= real_tolerance max(1, |mu|)
  bool outside = false;   ///< |mu| > 1
  /// "inside", or where it leaves the unit circle: "real > 1" (fold / saddle side),
  /// "real < -1" (period-doubling side), "complex pair" (Neimark-Sacker side).
  std::string where;
};

/// One sample of the orbit (grid or at an event, before / after the jump).
struct OrbitSample {
  double t = 0.0;
  int kind = 0;  ///< 0 grid, 1 before an event, 2 after
  Eigen::VectorXd x;
  Eigen::VectorXd g;
};

struct PeriodicOrbit {
  Eigen::VectorXd x0;  ///< the orbit's state at t = 0 (mod T)
  double forcing_period = 0.0;
  int period_multiple = 1;
  double period = 0.0;    ///< k T
  double residual = 0.0;  ///< |P_k(x0) - x0|_inf at the returned x0
  std::vector<NewtonIterate> history;
  std::vector<OrbitEvent> events;  ///< every event over one orbit period
  Eigen::VectorXd min_gap;         ///< per contact, the smallest g over the period (0 if impacting)
  Eigen::VectorXd min_gap_time;    ///< where
  Eigen::VectorXd min_flight_gap;  ///< per contact, the smallest interior minimum of a flight
                                   ///< (+infinity if none)
  std::vector<int> impacts_per_contact;
  double gap_scale = 0.0, velocity_scale = 0.0;
  Eigen::MatrixXd monodromy;                   ///< DP_k(x0)
  std::vector<FloquetMultiplier> multipliers;  ///< by decreasing modulus
  bool stable = false;                         ///< every |mu| < 1
  std::vector<OrbitSample> samples;            ///< one orbit period
};

/// Why shooting refused or failed.
enum class PeriodicFailure {
  Grazing,
  NotDifferentiable,
  NewtonFailed,
  SingularJacobian,
  Interrupted
};

/// \brief The shooting's refusal: a laws::NumericalError whose message names the reason, the
/// last iterate and its residual (also kept here).
class PeriodicOrbitError : public laws::NumericalError {
 public:
  PeriodicOrbitError(PeriodicFailure reason, const std::string& what, Eigen::VectorXd last,
                     double residual, std::vector<NewtonIterate> history)
      : laws::NumericalError(what),
        reason_(reason),
        last_(std::move(last)),
        residual_(residual),
        history_(std::move(history)) {}
  [[nodiscard]] PeriodicFailure reason() const { return reason_; }
  [[nodiscard]] const Eigen::VectorXd& lastIterate() const { return last_; }
  [[nodiscard]] double residual() const { return residual_; }
  [[nodiscard]] const std::vector<NewtonIterate>& history() const { return history_; }

 private:
  PeriodicFailure reason_;
  Eigen::VectorXd last_;
  double residual_;
  std::vector<NewtonIterate> history_;
};

/// \brief The state after `periods` forcing periods of the master from `x` at t = 0 (the
/// stroboscopic state after a transient: shooting's default initial guess).
[[nodiscard]] Eigen::VectorXd stroboscopicTransient(const StroboscopicMap& map,
                                                    const Eigen::VectorXd& x, int periods);

/// \brief Newton shooting for a fixed point of P_k from `guess`. Throws PeriodicOrbitError
/// (Newton failed: no sufficient decrease, singular DP_k - I, max_iterations; the orbit grazes
/// or its map is not differentiable) and laws::InputError (options, guess size).
[[nodiscard]] PeriodicOrbit findPeriodicOrbit(const StroboscopicMap& map,
                                              const Eigen::VectorXd& guess,
                                              const PeriodicOrbitOptions& options = {});

/// \brief The multipliers of a monodromy matrix, classified, by decreasing modulus.
[[nodiscard]] std::vector<FloquetMultiplier> floquetMultipliers(const Eigen::MatrixXd& monodromy,
                                                                double real_tolerance = 1e-10);

/// \brief The orbit's details from x0 (events, samples, minimum gaps, scales) over the map's
/// k periods; `orbit.x0` and the map's options are used.
void describeOrbit(const StroboscopicMap& map, const PeriodicOrbitOptions& options,
                   PeriodicOrbit& orbit);

}  // namespace impactkit::analysis
