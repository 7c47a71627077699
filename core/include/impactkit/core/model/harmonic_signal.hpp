#pragma once
/// \file
/// \brief HarmonicSignal: a finite sum of harmonics a_k cos(omega_k t + phi_k), the forcing f(t)
/// of eq. 2 and the rheonomic gap offset r(t).

#include <Eigen/Core>
#include <vector>

namespace impactkit::core {

/// One term a cos(omega t + phase); omega = 0 gives a constant a cos(phase).
struct Harmonic {
  Eigen::VectorXd amplitude;
  double omega = 0.0;  ///< rad/s
  double phase = 0.0;  ///< rad
};

/// A vector-valued sum of harmonics of fixed dimension. The empty sum is zero.
class HarmonicSignal {
 public:
  HarmonicSignal() = default;
  /// Zero signal of the given dimension.
  explicit HarmonicSignal(int dimension) : dimension_(dimension) {}
  /// Throws std::invalid_argument if the amplitudes differ in size or are not finite.
  HarmonicSignal(int dimension, std::vector<Harmonic> terms);

  [[nodiscard]] int dimension() const { return dimension_; }
  [[nodiscard]] const std::vector<Harmonic>& terms() const { return terms_; }
  [[nodiscard]] bool isZero() const { return terms_.empty(); }

  /// value(t), its first and second time derivatives, written into `out` (resized).
  void value(double t, Eigen::VectorXd& out) const;
  void derivative(double t, Eigen::VectorXd& out) const;
  void secondDerivative(double t, Eigen::VectorXd& out) const;
  [[nodiscard]] Eigen::VectorXd value(double t) const;
  [[nodiscard]] Eigen::VectorXd derivative(double t) const;

  /// An upper bound of sup_t |value(t)|_2: sum_k |a_k|_2 (Assumption A2's f_max; exact for one
  /// term).
  [[nodiscard]] double bound() const;
  /// The largest omega_k (0 for the empty sum).
  [[nodiscard]] double maxFrequency() const;

 private:
  int dimension_ = 0;
  std::vector<Harmonic> terms_;
};

}  // namespace impactkit::core
