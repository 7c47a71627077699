#pragma once
/// \file
/// \brief Private to laws: how every LCP solve ends. Clip round-off on degenerate components
/// (z >= 0), recompute w = A z + q in full (not trusting the candidate's w_J = 0), and check the
/// natural residual |min(z, w)|_inf against the problem scale max(|q|_inf, |A|_max |z|_inf):
/// above LcpOptions::residual_tolerance the solve throws LcpError. Two traversals of A, one
/// check: row by row on a small fixed-size block whose |A|_max is known, column by column on
/// raw column-major data (finding |A|_max in the same pass). Both sum w_i in the same order.

#include <Eigen/Core>
#include <algorithm>
#include <cmath>

#include "lcp_kernel.hpp"

namespace impactkit::laws::detail {

/// The residual relative to max(qscale, amax * zmax); throws above the tolerance.
inline double checkedResidual(double residual, double qscale, double amax, double zmax,
                              const LcpOptions& options, int m, LcpMethod method) {
  // An exactly complementary pair (the usual case for inactive contacts) needs no division.
  if (residual > 0.0) residual /= std::max(qscale, amax * zmax);
  if (!(residual <= options.residual_tolerance)) {
    throwResidualTooLarge(residual, options.residual_tolerance, m, method);
  }
  return residual;
}

/// z clipped at 0 in place; returns |z|_inf.
template <int N>
double clipNegative(int m_runtime, double* z) {
  const int m = N > 0 ? N : m_runtime;
  double zmax = 0.0;
  for (int i = 0; i < m; ++i) {
    z[i] = std::max(z[i], 0.0);
    zmax = std::max(zmax, z[i]);
  }
  return zmax;
}

/// a(r, c) reads A_rc of the m x m matrix (N > 0: m at compile time), whose |A|_max is amax;
/// qscale = max(|q|_inf, DBL_MIN). Returns the relative residual.
template <int N, class At>
double clipAndCheckResidual(int m_runtime, const At& a, const double* q, double* z, double* w,
                            double qscale, double amax, const LcpOptions& options,
                            LcpMethod method) {
  const int m = N > 0 ? N : m_runtime;
  const double zmax = clipNegative<N>(m, z);
  double residual = 0.0;
  for (int i = 0; i < m; ++i) {
    double s = q[i];
    for (int j = 0; j < m; ++j) s += a(i, j) * z[j];
    w[i] = s;
    residual = std::max(residual, std::abs(std::min(z[i], s)));
  }
  return checkedResidual(residual, qscale, amax, zmax, options, m, method);
}

/// The same on raw column-major A (leading dimension lda), |A|_max found on the way.
template <int N>
double clipAndCheckResidual(int m_runtime, const double* A, Eigen::Index lda, const double* q,
                            double* z, double* w, double qscale, const LcpOptions& options,
                            LcpMethod method) {
  const int m = N > 0 ? N : m_runtime;
  const double zmax = clipNegative<N>(m, z);
  for (int i = 0; i < m; ++i) w[i] = q[i];
  double amax = 0.0;
  for (int j = 0; j < m; ++j) {
    const double zj = z[j];
    const double* Aj = A + j * lda;
    for (int i = 0; i < m; ++i) {
      amax = std::max(amax, std::abs(Aj[i]));
      w[i] += Aj[i] * zj;
    }
  }
  double residual = 0.0;
  for (int i = 0; i < m; ++i) residual = std::max(residual, std::abs(std::min(z[i], w[i])));
  return checkedResidual(residual, qscale, amax, zmax, options, m, method);
}

}  // namespace impactkit::laws::detail
