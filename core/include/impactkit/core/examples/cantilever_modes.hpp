#pragma once
/// \file
/// \brief Eigenmodes of the clamped-free Euler-Bernoulli beam (eq. 49), for the Galerkin model
/// of Example 2 (eqs. 48-52). Lengths are in units of the beam length: xi = x / l.

#include <vector>

namespace impactkit::core {

/// The i-th root (i = 1, 2, ...) b_i = beta_i l of cos(b) cosh(b) + 1 = 0, solved numerically
/// (TOMS 748 bracketing on [(i - 1/2) pi, i pi]... refined to full double precision).
[[nodiscard]] double cantileverEigenvalue(int i);

/// Mode shape of eq. 49 and its derivatives with respect to xi = x / l, for beta l = b.
/// With this normalisation int_0^1 v_i v_j dxi = delta_ij (so int_0^l v_i v_j dx = l delta_ij).
struct CantileverMode {
  double b = 0.0;      ///< beta_i l
  double sigma = 0.0;  ///< (cos b + cosh b) / (sin b + sinh b)

  explicit CantileverMode(int i);
  [[nodiscard]] double value(double xi) const;
  /// d^2 v / dxi^2 (multiply by 1/l^2 for d^2 v / dx^2).
  [[nodiscard]] double secondDerivative(double xi) const;
  /// int_0^1 v dxi = -2 sigma / b in closed form (using cos b cosh b = -1); eq. 52 uses it.
  [[nodiscard]] double integral() const;
};

/// The interior zeros xi in (0, 1) of mode i (i - 1 of them), increasing.
[[nodiscard]] std::vector<double> cantileverNodes(int i);

}  // namespace impactkit::core
