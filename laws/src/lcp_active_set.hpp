#pragma once
/// \file
/// \brief Private to laws: one candidate active set J of an LCP on raw column-major data,
/// z_J = -A_JJ^-1 q_J, z = 0 off J, w = A z + q. Plain loops over caller-supplied scratch: for
/// the sizes of the impact laws (m <= 8) the fixed costs of dynamic-size Eigen expressions (GEMV
/// dispatch, blocked LLT) dominate the arithmetic. Blocks of size 1 to 3 use the closed forms of
/// lcp_spd_block.hpp; larger blocks a Cholesky factor of the lower triangle (as Eigen's LLT). A
/// block that is not positive definite throws.

#include <algorithm>
#include <cmath>

#include "lcp_kernel.hpp"
#include "lcp_spd_block.hpp"

namespace impactkit::laws::detail {

/// N > 0: the size at compile time (every loop unrolls); N = 0: the runtime size m.
template <int N>
class ActiveSetSolver {
 public:
  // Scratch: block (m*m doubles), rhs (m doubles), index (m ints).
  ActiveSetSolver(int m, const double* A, Eigen::Index lda, const double* q, double* block,
                  double* rhs, int* index)
      : m_(N > 0 ? N : m), A_(A), lda_(lda), q_(q), L_(block), y_(rhs), index_(index) {}

  [[nodiscard]] double operator()(int i, int j) const { return A_[i + j * lda_]; }

  // Computes z and w for the active set {i : active[i]}; returns the largest sign violation
  // max(-z_J, -w_notJ, 0).
  double evaluate(const bool* active, double* z, double* w) {
    const int m = N > 0 ? N : m_;
    const ActiveSetSolver& a = *this;
    int k = 0;
    for (int i = 0; i < m; ++i) {
      z[i] = 0.0;
      if (active[i]) index_[k++] = i;
    }
    if (k == 1) {
      const int i = index_[0];
      solveSpdBlock1(a, i, q_[i], y_);
    } else if (k == 2) {
      const int i = index_[0];
      const int j = index_[1];
      solveSpdBlock2(a, i, j, q_[i], q_[j], y_);
    } else if (k == 3) {
      const int i = index_[0];
      const int j = index_[1];
      const int l = index_[2];
      solveSpdBlock3(a, i, j, l, q_[i], q_[j], q_[l], y_);
    } else if (k > 3) {
      cholesky(k);
    }
    for (int b = 0; b < k; ++b) z[index_[b]] = y_[b];
    double violation = 0.0;
    for (int i = 0; i < m; ++i) {
      double wi = q_[i];
      for (int b = 0; b < k; ++b) wi += a(i, index_[b]) * y_[b];
      w[i] = wi;
      violation = std::max(violation, active[i] ? -z[i] : -wi);
    }
    return violation;
  }

 private:
  // y = -A_JJ^-1 q_J by L L^T = A_JJ (row-major lower triangle in L_, stride m, with the
  // reciprocal of each diagonal entry stored on the diagonal).
  void cholesky(int k) {
    const int m = N > 0 ? N : m_;
    const ActiveSetSolver& a = *this;
    for (int r = 0; r < k; ++r) {
      const int ir = index_[r];
      double* Lr = L_ + r * m;
      for (int b = 0; b < r; ++b) {
        const double* Lb = L_ + b * m;
        double s = a(ir, index_[b]);
        for (int c = 0; c < b; ++c) s -= Lr[c] * Lb[c];
        Lr[b] = s * Lb[b];
      }
      double d = a(ir, ir);
      for (int c = 0; c < r; ++c) d -= Lr[c] * Lr[c];
      if (!(d > 0.0)) throwNotPositiveDefinite(k);
      Lr[r] = 1.0 / std::sqrt(d);
      double s = -q_[ir];
      for (int c = 0; c < r; ++c) s -= Lr[c] * y_[c];
      y_[r] = s * Lr[r];
    }
    for (int r = k - 1; r >= 0; --r) {
      double s = y_[r];
      for (int c = r + 1; c < k; ++c) s -= L_[c * m + r] * y_[c];
      y_[r] = s * L_[r * m + r];
    }
  }

  int m_;
  const double* A_;
  Eigen::Index lda_;
  const double* q_;
  double* L_;
  double* y_;
  int* index_;
};

}  // namespace impactkit::laws::detail
