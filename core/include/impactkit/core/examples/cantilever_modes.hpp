#pragma once
/// \file
/// \brief Eigenmodes of the clamped-free Euler-Bernoulli beam (eq. 49), for the Galerkin model
/// of Example 2 (eqs. 48-52). Lengths are in units of the beam length: xi = x / l.

#include <vector>

namespace impactkit::core {

/// The i-th root (i = 1, 2, ...) b_i = beta_i l of cos(b) cosh(b) + 1 = 0, solved numerically as
/// the root of cos b + 1 / cosh b (no overflow: 1 / cosh b = 0 for b > 710, where the root is
/// (i - 1/2) pi to round-off) by TOMS 748 on [(i - 1) pi, i pi], to full double precision.
[[nodiscard]] double cantileverEigenvalue(int i);

/// Mode shape of eq. 49 and its derivatives with respect to xi = x / l, for beta l = b.
/// With this normalisation int_0^1 v_i v_j dxi = delta_ij (so int_0^l v_i v_j dx = l delta_ij).
/// Modes 1-3 (the paper's) are evaluated by eq. 49 as printed, bit for bit as before; from mode 4
/// on by the same function rewritten without the cancellation of cosh x against sigma sinh x
/// (which loses log10(e^b) digits, 9 at mode 7) and without overflow of cosh b (b > 710):
/// -cosh x + sigma sinh x = (sigma - 1) e^x / 2 - (sigma + 1) e^-x / 2 with
/// (sigma - 1) e^b / 2 = (cos b - sin b + e^-b) / (1 - e^-2b + 2 sin b e^-b).
struct CantileverMode {
  /// Modes evaluated by eq. 49 as printed.
  static constexpr int kPrintedFormModes = 3;
  double b = 0.0;      ///< beta_i l
  double sigma = 0.0;  ///< (cos b + cosh b) / (sin b + sinh b)

  explicit CantileverMode(int i);
  [[nodiscard]] double value(double xi) const;
  /// d^2 v / dxi^2 (multiply by 1/l^2 for d^2 v / dx^2).
  [[nodiscard]] double secondDerivative(double xi) const;
  /// int_0^1 v dxi = -2 sigma / b in closed form (using cos b cosh b = -1); eq. 52 uses it.
  [[nodiscard]] double integral() const;

 private:
  [[nodiscard]] double hyperbolic(double x) const;  ///< -cosh x + sigma sinh x, stable form
  bool stable_ = false;
  double growth_ = 0.0;  ///< (sigma - 1) e^b / 2
};

/// The interior zeros xi in (0, 1) of mode i (i - 1 of them), increasing.
[[nodiscard]] std::vector<double> cantileverNodes(int i);

}  // namespace impactkit::core
