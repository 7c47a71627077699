#pragma once
/// \file
/// \brief Private to laws: y = -A_SS^-1 q_S for a symmetric positive definite principal block of
/// size 1, 2 or 3 in closed form (Cramer's rule / the symmetric adjugate of the lower triangle,
/// one division), positive definiteness by Sylvester's criterion (LcpError otherwise). Shared by
/// the runtime-size kernel (lcp.cpp) and the fixed-size one (lcp_small_fixed.hpp), so
/// both compute bit-identical candidates. `a(r, c)` reads A_rc; i, j, l index the block's rows
/// and qi, qj, ql are the matching entries of q.

#include "lcp_kernel.hpp"

namespace impactkit::laws::detail {

template <class At>
inline void solveSpdBlock1(const At& a, int i, double qi, double* y) {
  const double d = a(i, i);
  if (!(d > 0.0)) throwNotPositiveDefinite(1);
  y[0] = -qi / d;
}

template <class At>
inline void solveSpdBlock2(const At& a, int i, int j, double qi, double qj, double* y) {
  const double aii = a(i, i);
  const double aji = a(j, i);
  const double ajj = a(j, j);
  const double det = aii * ajj - aji * aji;
  if (!(aii > 0.0) || !(det > 0.0)) throwNotPositiveDefinite(2);
  const double inv = 1.0 / det;
  y[0] = (-qi * ajj + qj * aji) * inv;
  y[1] = (-qj * aii + qi * aji) * inv;
}

/// The 3x3 block [a b c; b d e; c e f] given by its lower triangle.
inline void solveSpdBlock3(double a0, double b0, double c0, double d0, double e0, double f0,
                           double qi, double qj, double ql, double* y) {
  // Symmetric adjugate: one division.
  const double c00 = d0 * f0 - e0 * e0;
  const double c01 = c0 * e0 - b0 * f0;
  const double c02 = b0 * e0 - c0 * d0;
  const double c11 = a0 * f0 - c0 * c0;
  const double c12 = b0 * c0 - a0 * e0;
  const double c22 = a0 * d0 - b0 * b0;
  const double det = a0 * c00 + b0 * c01 + c0 * c02;
  if (!(a0 > 0.0) || !(c22 > 0.0) || !(det > 0.0)) throwNotPositiveDefinite(3);
  const double inv = -1.0 / det;
  y[0] = (c00 * qi + c01 * qj + c02 * ql) * inv;
  y[1] = (c01 * qi + c11 * qj + c12 * ql) * inv;
  y[2] = (c02 * qi + c12 * qj + c22 * ql) * inv;
}

template <class At>
inline void solveSpdBlock3(const At& a, int i, int j, int l, double qi, double qj, double ql,
                           double* y) {
  solveSpdBlock3(a(i, i), a(j, i), a(l, i), a(j, j), a(l, j), a(l, l), qi, qj, ql, y);
}

}  // namespace impactkit::laws::detail
