#pragma once
/// \file
/// \brief LyapunovSpectrum: the Lyapunov exponents of a trajectory by QR re-orthonormalisation of
/// its tangent map (Benettin et al. 1980, Shimada and Nagashima 1979).
///
/// An n x k orthonormal basis Q_0 (initialBasis: generic, fixed) is carried along the
/// trajectory by the tangent map Phi(t_{j+1}, t_j) (flow phases and the saltation matrices of the
/// events between them, from a TangentStepper) and re-orthonormalised every `renormalise` seconds
/// by a Householder QR (Eigen::HouseholderQR, no Gram-Schmidt):
///     Phi(t_{j+1}, t_j) Q_j = Q_{j+1} R_{j+1},   R upper triangular, R_ii > 0 (column signs),
///     lambda_i = lim (1 / (t_N - T_0)) sum_{j : t_j > T_0} log R_{j,ii},   i = 1..k,
/// the sum starting after the transient T_0 (before it Q is re-orthonormalised but nothing is
/// summed, so that Q_j turns into the Oseledets directions). The running estimate at t_j is the sum
/// so far over t_j - T_0. The horizon after T_0 is cut into `windows` consecutive windows of whole
/// intervals; the estimate of window w is its own sum over its duration, the reported exponent the
/// whole sum over the whole duration (the duration-weighted mean of the windows), and its
/// uncertainty the standard error of the window estimates, s / sqrt(W) (s their sample standard
/// deviation): the windows are treated as independent samples, which holds once a window is much
/// longer than the correlation time of the finite-time exponents. The per-window estimates are kept
/// so that a change of regime shows.
///
/// The finite-time exponents: the largest exponent over consecutive blocks of
/// `finite_time_intervals` intervals, (sum of log R_11 over the block) / (block duration), whose
/// histogram shows how unevenly the stretching is spread along the trajectory.
///
/// Captures into persistent contact: the saltation matrix of a capture is singular (the
/// constrained directions are lost), so Phi(t, 0) loses rank for good and the exponents of the lost
/// directions are -infinity. After an advance that reports a capture, every i with
/// R_ii <= capture_rank_tolerance * max_j R_jj is marked killed: its exponent is -infinity from
/// then on (its sum, the running estimate and every window from that one on), never NaN; its
/// column of Q stays an orthonormal complement (Householder QR) that nothing is summed from. An
/// R_ii that is exactly 0 without a reported capture is killed the same way. Kaplan-Yorke:
///     D_KY = j + (lambda_1 + ... + lambda_j) / |lambda_{j+1}|,
/// j the largest index with lambda_1 + ... + lambda_j >= 0 (exponents in decreasing order;
/// D_KY = 0 if lambda_1 < 0, = k if all partial sums are >= 0; a -infinity lambda_{j+1} gives j).

#include <Eigen/Core>
#include <cstddef>
#include <functional>
#include <limits>
#include <nlohmann/json.hpp>
#include <vector>

namespace impactkit::analysis {

/// What one advance of the tangent basis met.
struct TangentAdvance {
  std::size_t events = 0;  ///< events resolved during the advance
  bool capture = false;    ///< a capture into persistent contact (a singular saltation matrix)
  /// sum of log|det S| over the advance's saltation matrices (-infinity with a capture).
  double log_det_saltation = 0.0;
  /// int tr(A) dt over the advance's smooth phases (A the (q, u) generator of each mode).
  double trace_integral = 0.0;
};

/// The tangent dynamics the spectrum needs: one trajectory, carried forward in time, and an n x k
/// basis carried with it. core::TangentPropagator is adapted to it (lyapunov_study.cpp); the tests
/// give it closed-form flows.
class TangentStepper {
 public:
  virtual ~TangentStepper() = default;
  /// n: the dimension of the tangent space (2f: q then u).
  [[nodiscard]] virtual int dimension() const = 0;
  /// The time the trajectory has reached.
  [[nodiscard]] virtual double time() const = 0;
  /// Advances the trajectory to t_next > time() and Q <- Phi(t_next, time()) Q.
  virtual TangentAdvance advance(double t_next, Eigen::MatrixXd& Q) = 0;
};

/// Options of the spectrum; the field paths of its errors are `lyapunov.<member>`.
struct LyapunovOptions {
  double t_end = 0.0;              ///< end of the run (> transient)
  double transient = 0.0;          ///< T_0 >= 0: nothing is summed before it
  int exponents = 0;               ///< k in 1..n; 0: all n
  double renormalise = 0.5;        ///< the re-orthonormalisation interval (s, > 0)
  int windows = 10;                ///< independent windows for the uncertainty (>= 2)
  int finite_time_intervals = 10;  ///< intervals per finite-time exponent (>= 1)
  int histogram_bins = 30;         ///< bins of the finite-time histogram (>= 1)
  /// After a capture, R_ii <= this * max_j R_jj marks exponent i as -infinity (in (0, 1)). The
  /// lost directions come out of a singular saltation matrix at round-off level (~1e-16 of the
  /// others) while a direction that merely contracts by a factor 1e-9 over one interval is kept.
  double capture_rank_tolerance = 1e-9;
  /// Validates; throws laws::InputError with the path `lyapunov.<member>` (and t_end).
  void check(int dimension) const;
  /// Number of intervals after the transient (the last one may be shorter).
  [[nodiscard]] std::size_t intervals() const;
};

/// The running estimates after an interval.
struct LyapunovRunning {
  double t = 0.0;
  std::size_t interval = 0;   ///< intervals summed so far (after the transient)
  std::size_t intervals = 0;  ///< of all
  Eigen::VectorXd estimates;  ///< sum / (t - T_0); -infinity for killed exponents
  std::size_t events = 0;     ///< events met so far (transient included)
};

/// The result.
struct LyapunovResult {
  Eigen::VectorXd exponents;    ///< lambda_i in QR order (decreasing once converged); -inf killed
  Eigen::VectorXd uncertainty;  ///< standard error of the window estimates (NaN when killed)
  Eigen::MatrixXd windows;      ///< k x W window estimates (-inf from a killed window on)
  std::vector<double> window_start, window_end;
  std::vector<bool> killed;       ///< exponent i is -infinity (a capture removed its direction)
  std::vector<double> killed_at;  ///< the time it was killed (NaN when not)
  double sum = 0.0;               ///< sum of the exponents (-inf if one is)
  double kaplan_yorke = 0.0;
  double sum_log_det_saltation = 0.0;  ///< over the summed horizon (-inf with a capture)
  double trace_integral = 0.0;         ///< int tr(A) dt over the summed horizon
  /// Liouville: (trace_integral + sum_log_det_saltation) / (t_end - T_0), what `sum` must equal
  /// when k = n (det Phi = exp(int tr A) prod det S).
  double liouville_sum = 0.0;
  std::size_t events = 0, summed_events = 0, captures = 0;
  std::vector<double> finite_time;  ///< finite-time largest exponents (finite ones)
  std::size_t finite_time_minus_inf = 0;
  std::vector<double> histogram_edges;  ///< histogram_bins + 1 edges
  std::vector<std::size_t> histogram_counts;
  double finite_time_duration = 0.0;  ///< finite_time_intervals * renormalise
};

/// Q_0: the orthonormalised (Householder QR) columns of a fixed quasi-random n x k matrix. Generic
/// on purpose: a coordinate basis can start inside an invariant subspace that the dynamics never
/// leaves (a mode decoupled from every contact), whose exponents would then come out of order.
[[nodiscard]] Eigen::MatrixXd initialBasis(int n, int k);

/// The Kaplan-Yorke dimension of exponents (sorted here into decreasing order first).
[[nodiscard]] double kaplanYorkeDimension(const Eigen::VectorXd& exponents);

/// The algorithm as a state machine, so that a run can be checkpointed between intervals
/// (state()/restore()) and resumed.
class LyapunovSpectrum {
 public:
  /// Checks the options against the stepper's dimension (laws::InputError).
  LyapunovSpectrum(const LyapunovOptions& options, int dimension);

  /// Advances the stepper through the next interval (the transient first, then the summed ones)
  /// and re-orthonormalises. Returns false once t_end was reached (nothing done). Throws
  /// laws::NumericalError if the tangent map is not finite.
  bool step(TangentStepper& stepper);
  [[nodiscard]] bool done() const;
  /// The running estimates (after the last step).
  [[nodiscard]] LyapunovRunning running() const;
  [[nodiscard]] LyapunovResult result() const;
  [[nodiscard]] const Eigen::MatrixXd& basis() const { return Q_; }
  [[nodiscard]] double time() const { return t_; }

  /// Everything but the stepper, as JSON (doubles written exactly: the resumed run is the same to
  /// the last bit); restore() throws laws::InputError("lyapunov.resume", ...) for a state of other
  /// dimensions.
  [[nodiscard]] nlohmann::json state() const;
  void restore(const nlohmann::json& state);

 private:
  LyapunovOptions o_;
  int n_ = 0, k_ = 0;
  std::size_t total_ = 0;  // summed intervals
  double t_ = 0.0;
  bool in_transient_ = true;
  std::size_t interval_ = 0;  // summed intervals done
  Eigen::MatrixXd Q_;
  Eigen::VectorXd sums_;
  Eigen::MatrixXd window_sums_;
  std::vector<double> window_start_, window_end_;
  std::vector<bool> killed_;
  std::vector<double> killed_at_;
  std::vector<int> killed_window_;
  double sum_log_det_ = 0.0, trace_integral_ = 0.0;
  std::size_t events_ = 0, summed_events_ = 0, captures_ = 0;
  double ft_sum_ = 0.0, ft_duration_ = 0.0;
  int ft_count_ = 0;
  bool ft_killed_ = false;
  std::vector<double> finite_time_;
  std::size_t ft_minus_inf_ = 0;
};

}  // namespace impactkit::analysis
