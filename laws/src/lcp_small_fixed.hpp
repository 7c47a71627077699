#pragma once
/// \file
/// \brief Private to laws: the LCP of a small closed set, |J| = K <= kMaxClosedFormSize (every
/// impact of the examples, both Poisson phases included), for a compile-time K, taken by the
/// impact laws under LcpMethod::Automatic.
///
/// The same algorithm as the general kernel (lcp.cpp) with principal pivoting: Murty's
/// least-index rule from the sign-pattern guess {a : q_a < 0} (lcp_pivoting.hpp), the same
/// closed forms per active set (lcp_spd_block.hpp), the same feasibility slack, clipping,
/// residual check (lcp_residual.hpp) and LcpError messages. Pivoting, not enumeration: on the
/// benchmark's data it tries 1.50 active sets per 3x3 LCP against enumeration's 2.23 (binary
/// order after a wrong guess), the same unique solution. What it saves is the generic machinery:
/// G_JJ is gathered and checked once per impact into a fixed-size array shared by both Poisson
/// phases, every loop has a compile-time bound, and nothing goes through the runtime-size
/// kernel, its scratch set-up or an Eigen temporary. The factor of an active block is its closed
/// form (one division), computed when the candidate is tried: precomputing the reciprocals of
/// all blocks once per impact was measured slower (Poisson m = 2: 61 vs 58 ns), since the
/// expansion phase usually has the empty active set and needs no division at all. Results agree
/// with the general kernels to round-off (tests/laws/test_impact_law.cpp, suite
/// closed_form_path).

#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <type_traits>

#include "lcp_kernel.hpp"
#include "lcp_pivoting.hpp"
#include "lcp_residual.hpp"
#include "lcp_spd_block.hpp"

namespace impactkit::laws::detail {

/// Largest closed set solved by the fixed-size path (8 candidate active sets).
inline constexpr int kMaxClosedFormSize = 3;

/// Only under Automatic: a forced Enumeration or PrincipalPivoting runs the general kernel the
/// caller asked for, which is also what the tests compare the closed forms against.
inline bool closedFormApplies(int k, const LcpOptions& options) {
  return k >= 1 && k <= kMaxClosedFormSize && options.method == LcpMethod::Automatic;
}

/// Calls f(std::integral_constant<int, K>{}) with K = k, for 1 <= k <= kMaxClosedFormSize.
template <class F>
void withClosedFormSize(int k, F&& f) {
  static_assert(kMaxClosedFormSize == 3);
  switch (k) {
    case 1:
      return f(std::integral_constant<int, 1>{});
    case 2:
      return f(std::integral_constant<int, 2>{});
    default:
      return f(std::integral_constant<int, 3>{});
  }
}

/// The LCP (G_JJ, q) for K closed contacts J (indices into G), G_JJ gathered once.
template <int K>
class SmallFixedLcp {
 public:
  SmallFixedLcp(const Eigen::Ref<const Eigen::MatrixXd>& G, const std::array<int, K>& J) {
    bool finite = true;
    for (int b = 0; b < K; ++b) {
      for (int a = 0; a < K; ++a) {
        const double v = G(J[a], J[b]);
        finite = finite && std::isfinite(v);
        g_[a][b] = v;
        amax_ = std::max(amax_, std::abs(v));
      }
    }
    if (!finite) throw LcpError("LCP data contain NaN or Inf (Delassus block G_JJ)");
  }

  /// (G_JJ)_ab.
  [[nodiscard]] double operator()(int a, int b) const { return g_[a][b]; }

  /// z solves 0 <= z ⊥ w = G_JJ z + q >= 0; returns the relative natural residual.
  double solve(const double* q, double* z, double* w, const LcpOptions& options) const {
    double qscale = std::numeric_limits<double>::min();
    MaskActiveSet S{0U};
    for (int a = 0; a < K; ++a) {
      if (!std::isfinite(q[a])) throw LcpError("LCP data contain NaN or Inf (velocity vector)");
      if (q[a] < 0.0) S.bits |= 1U << a;
      qscale = std::max(qscale, std::abs(q[a]));
    }
    const double slack = options.feasibility_tolerance * qscale;
    principalPivoting<K>(
        K, S, [&](const MaskActiveSet& s) { evaluate(s.bits, q, z, w); }, z, w, slack,
        options.max_pivots);
    return clipAndCheckResidual<K>(K, *this, q, z, w, qscale, amax_, options,
                                   LcpMethod::PrincipalPivoting);
  }

 private:
  // z_S = -G_SS^-1 q_S on the active set S (a bit mask), z = 0 off S, w = G_JJ z + q.
  void evaluate(unsigned S, const double* q, double* z, double* w) const {
    const SmallFixedLcp& g = *this;
    std::array<int, K> idx{};
    std::array<double, K> y{};
    int k = 0;
    for (int a = 0; a < K; ++a) {
      z[a] = 0.0;
      if ((S >> a) & 1U) idx[k++] = a;
    }
    if (k == 1) solveSpdBlock1(g, idx[0], q[idx[0]], y.data());
    if constexpr (K >= 2) {
      if (k == 2) solveSpdBlock2(g, idx[0], idx[1], q[idx[0]], q[idx[1]], y.data());
    }
    if constexpr (K == 3) {
      if (k == 3) {
        solveSpdBlock3(g_[0][0], g_[1][0], g_[2][0], g_[1][1], g_[2][1], g_[2][2], q[0], q[1],
                       q[2], y.data());
      }
    }
    for (int b = 0; b < k; ++b) z[idx[b]] = y[b];
    for (int a = 0; a < K; ++a) {
      double wa = q[a];
      for (int b = 0; b < k; ++b) wa += g_[a][idx[b]] * y[b];
      w[a] = wa;
    }
  }

  double g_[K][K];
  double amax_ = 0.0;
};

}  // namespace impactkit::laws::detail
