#pragma once
/// \file
/// \brief Private to laws: principal pivoting (Murty's least-index method) for an LCP with a
/// P-matrix. From the caller's starting active set (the sign-pattern guess {i : q_i < 0}),
/// evaluate the candidate and flip the least index whose sign is violated beyond `slack`
/// (z_i < -slack on the active set, w_i < -slack off it), until none is. Finite for every
/// P-matrix; `max_pivots` only guards round-off cycling (LcpError). Used by the runtime-size
/// kernel (lcp.cpp, active set as bool flags) and the fixed-size one (lcp_small_fixed.hpp, a bit
/// mask).

#include "lcp_kernel.hpp"

namespace impactkit::laws::detail {

/// Active set as one bool per component.
struct FlagActiveSet {
  bool* flags;
  [[nodiscard]] bool test(int i) const { return flags[i]; }
  void flip(int i) const { flags[i] = !flags[i]; }
};

/// Active set as a bit mask (at most 32 components).
struct MaskActiveSet {
  unsigned bits;
  [[nodiscard]] bool test(int i) const { return ((bits >> i) & 1U) != 0U; }
  void flip(int i) { bits ^= 1U << i; }
};

/// Pivots from S (updated in place) until feasible; evaluate(S) writes the candidate's z and w
/// (m entries each). N > 0 is the size at compile time, N = 0 the runtime size m. Returns the
/// number of candidates tried (pivots + 1).
template <int N, class ActiveSet, class Evaluate>
int principalPivoting(int m_runtime, ActiveSet& S, Evaluate&& evaluate, const double* z,
                      const double* w, double slack, int max_pivots) {
  const int m = N > 0 ? N : m_runtime;
  for (int candidates = 1;; ++candidates) {
    evaluate(S);
    int flip = -1;
    for (int i = 0; i < m; ++i) {
      const bool active = S.test(i);
      if ((active && z[i] < -slack) || (!active && w[i] < -slack)) {
        flip = i;
        break;
      }
    }
    if (flip < 0) return candidates;
    if (candidates > max_pivots) throwPivotLimit(max_pivots, m);
    S.flip(flip);
  }
}

}  // namespace impactkit::laws::detail
