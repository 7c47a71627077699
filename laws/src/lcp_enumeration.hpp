#pragma once
/// \file
/// \brief Private to laws: enumeration of the active sets of an LCP. Candidate b XOR guess for
/// b = 0, 1, ..., 2^m - 1: the sign-pattern guess {i : q_i < 0} first, then all others in binary
/// order; the first whose sign violation is within `slack` wins. Should none be (round-off on a
/// degenerate problem), the least infeasible candidate is re-evaluated and left to the residual
/// check. Complete and simple, 2^m candidates at worst (lcp.hpp: kMaxEnumerationSize).

#include <cstdint>
#include <limits>

#include "lcp_kernel.hpp"

namespace impactkit::laws::detail {

/// evaluate(active) writes the candidate's z and w and returns its largest sign violation
/// max(-z_J, -w_notJ, 0). N > 0 is the size at compile time, N = 0 the runtime size m. Leaves z
/// and w at the chosen candidate; returns the number of candidates tried.
template <int N, class Evaluate>
int enumerateActiveSets(int m_runtime, const bool* guess, bool* active, Evaluate&& evaluate,
                        double slack) {
  const int m = N > 0 ? N : m_runtime;
  int candidates = 0;
  const std::uint64_t count = std::uint64_t{1} << m;
  double best = std::numeric_limits<double>::infinity();
  std::uint64_t best_b = 0;
  for (std::uint64_t b = 0; b < count; ++b) {
    for (int i = 0; i < m; ++i) active[i] = guess[i] != (((b >> i) & 1U) != 0U);
    ++candidates;
    const double v = evaluate(active);
    if (v <= slack) {
      best = v;
      best_b = b;
      break;
    }
    if (v < best) {
      best = v;
      best_b = b;
    }
  }
  if (best > slack) {  // no candidate within the slack: take the least infeasible, checked later
    for (int i = 0; i < m; ++i) active[i] = guess[i] != (((best_b >> i) & 1U) != 0U);
    evaluate(active);
  }
  return candidates;
}

}  // namespace impactkit::laws::detail
