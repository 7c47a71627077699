#pragma once
/// \file
/// \brief Private to the laws library: the allocation-free LCP kernel on raw column-major data,
/// shared by solveLcp (lcp.cpp) and the impact laws (impact_law.cpp), which call it on stack
/// copies of G_JJ to avoid every Eigen temporary in the hot path of small impacts.
///
/// The LCP module of laws, one algorithm per file (as Siconos' numerics LCP solvers):
///  - lcp.cpp                 the public solveLcp, method resolution and the general kernel
///                            solveLcpRaw (runtime or compile-time size, any method), with its
///                            candidate evaluation (closed-form blocks of size 1-3, a Cholesky
///                            factor above);
///  - lcp_enumeration.hpp     enumeration of active sets from the sign-pattern guess;
///  - lcp_pivoting.hpp        principal pivoting (Murty's least-index rule);
///  - lcp_spd_block.hpp       the closed-form SPD solves of size 1-3 both kernels share;
///  - lcp_residual.hpp        clipping and the residual check every solve ends with;
///  - lcp_small_fixed.hpp     the compile-time size kernel of the impact laws' small closed sets;
///  - lcp_closed_set.hpp      the runtime-size LCP of a closed set (G_JJ gathered from G).

#include <Eigen/Core>
#include <array>
#include <charconv>
#include <string>

#include "impactkit/laws/lcp.hpp"

namespace impactkit::laws::detail {

/// x in the shortest form that reads back to the same double (std::to_chars, like %g without
/// lost digits: 1e-12, 2.5e-09, 0.001), or to `digits` significant digits if digits > 0, for
/// error messages. std::to_string would print %f: "0.000000" for 1e-12. laws links no
/// formatting library.
inline std::string numberText(double x, int digits = 0) {
  std::array<char, 64> buf{};
  const auto r = digits > 0 ? std::to_chars(buf.data(), buf.data() + buf.size(), x,
                                            std::chars_format::general, digits)
                            : std::to_chars(buf.data(), buf.data() + buf.size(), x);
  return {buf.data(), r.ptr};
}

/// LCPs up to this size are solved on stack scratch (no heap allocation).
inline constexpr int kSmallLcpCapacity = 8;

/// The method actually used for an LCP of size m (Automatic resolved by kMaxEnumerationSize);
/// throws LcpError when enumeration is asked for above its hard cap.
[[nodiscard]] LcpMethod resolveMethod(int m, const LcpOptions& options);

/// Solves 0 <= z ⊥ w = A z + q >= 0 for the m x m matrix A stored column-major with leading
/// dimension lda, by the resolved `method` (not Automatic). Writes z and w (m entries each) and
/// the number of candidates tried; returns the relative natural residual. Throws LcpError as
/// solveLcp does. Allocates only when m > kSmallLcpCapacity.
double solveLcpRaw(int m, const double* A, Eigen::Index lda, const double* q, double* z, double* w,
                   const LcpOptions& options, LcpMethod method, int& candidates);

/// The LcpErrors of every kernel, one wording each (out of line: cold paths).
[[noreturn]] void throwNotPositiveDefinite(int k);
[[noreturn]] void throwPivotLimit(int max_pivots, int m);
[[noreturn]] void throwResidualTooLarge(double residual, double tolerance, int m,
                                        LcpMethod method);

}  // namespace impactkit::laws::detail
