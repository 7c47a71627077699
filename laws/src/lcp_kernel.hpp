#pragma once
/// \file
/// \brief Private to the laws library: the allocation-free LCP kernel on raw column-major data,
/// shared by solveLcp (lcp.cpp) and the impact laws (impact_law.cpp), which call it on stack
/// copies of G_JJ to avoid every Eigen temporary in the hot path of small impacts.

#include <Eigen/Core>

#include "impactkit/laws/lcp.hpp"

namespace impactkit::laws::detail {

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

}  // namespace impactkit::laws::detail
