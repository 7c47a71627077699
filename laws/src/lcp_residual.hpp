#pragma once
/// \file
/// \brief Private to laws: how every LCP solve ends. Clip round-off on degenerate components
/// (z >= 0), recompute w = A z + q in full (not trusting the candidate's w_J = 0), and check the
/// natural residual |min(z, w)|_inf against the problem scale max(|q|_inf, |A|_max |z|_inf):
/// above LcpOptions::residual_tolerance the solve throws LcpError.

#include <algorithm>
#include <cmath>

#include "lcp_kernel.hpp"

namespace impactkit::laws::detail {

/// a(r, c) reads A_rc of the m x m matrix (N > 0: m at compile time); qscale = max(|q|_inf,
/// DBL_MIN) and amax = |A|_max as computed by the caller. Returns the relative residual.
template <int N, class At>
double clipAndCheckResidual(int m_runtime, const At& a, const double* q, double* z, double* w,
                            double qscale, double amax, const LcpOptions& options,
                            LcpMethod method) {
  const int m = N > 0 ? N : m_runtime;
  double zmax = 0.0;
  for (int i = 0; i < m; ++i) {
    z[i] = std::max(z[i], 0.0);
    zmax = std::max(zmax, z[i]);
  }
  double residual = 0.0;
  for (int i = 0; i < m; ++i) {
    double s = q[i];
    for (int j = 0; j < m; ++j) s += a(i, j) * z[j];
    w[i] = s;
    residual = std::max(residual, std::abs(std::min(z[i], s)));
  }
  // An exactly complementary pair (the usual case for inactive contacts) needs no division.
  if (residual > 0.0) residual /= std::max(qscale, amax * zmax);
  if (!(residual <= options.residual_tolerance)) {
    throwResidualTooLarge(residual, options.residual_tolerance, m, method);
  }
  return residual;
}

}  // namespace impactkit::laws::detail
