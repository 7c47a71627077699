#pragma once
/// \file
/// \brief Exact solution of the linear complementarity problem 0 <= z ⊥ w = A z + q >= 0
/// for symmetric positive definite A (the Delassus blocks G_JJ of eqs. 12-14).
///
/// With A SPD (a P-matrix) the LCP has exactly one solution for every q, and it is found
/// exactly (up to round-off) by locating its active set {i : z_i > 0}:
///  - Enumeration: every active set J is tried, the sign-pattern guess {i : q_i < 0} first;
///    the one whose solution z_J = -A_JJ^-1 q_J is feasible (z_J >= 0, w_notJ >= 0) wins.
///    Complete and simple, 2^m candidates at worst: used up to kMaxEnumerationSize.
///  - Principal pivoting (Murty's least-index method): start from the sign-pattern guess and
///    flip the least-index infeasible component until feasible. Finite for every P-matrix.
/// Both are exact (no iteration tolerance): the only tolerance is the feasibility slack that
/// absorbs round-off on degenerate components (z_i = w_i = 0).

#include <Eigen/Core>
#include <array>
#include <stdexcept>
#include <string>

#include "impactkit/laws/enum_names.hpp"
#include "impactkit/laws/errors.hpp"

namespace impactkit::laws {

/// Largest LCP size solved by enumeration under LcpMethod::Automatic (2^4 = 16 active sets).
/// Above it principal pivoting is faster (docs/benchmarks.md: m = 8 Newton impact 6.3 us by
/// enumeration vs 0.74 us by pivoting); both are exact and cross-checked up to m = 10 in tests.
inline constexpr int kMaxEnumerationSize = 4;

enum class LcpMethod { Automatic, Enumeration, PrincipalPivoting };

/// The names of LcpMethod (enum_names.hpp).
constexpr auto enumNames(LcpMethod) {
  return std::array{EnumName<LcpMethod>{LcpMethod::Automatic, "automatic"},
                    EnumName<LcpMethod>{LcpMethod::Enumeration, "enumeration"},
                    EnumName<LcpMethod>{LcpMethod::PrincipalPivoting, "principal-pivoting"}};
}

struct LcpOptions {
  LcpMethod method = LcpMethod::Automatic;
  /// Feasibility slack, relative to the problem scale max(|q|_inf, |A|_max |z|_inf): a candidate
  /// with z_J >= -slack and w_notJ >= -slack is accepted. Absorbs round-off on degenerate
  /// components only; it never lets a genuinely infeasible active set through.
  double feasibility_tolerance = 1e-11;
  /// After the solve, the natural residual |min(z, w)|_inf relative to the problem scale must be
  /// below this, or the solve is reported as failed (LcpError).
  double residual_tolerance = 1e-9;
  /// Cap on principal pivots (a P-matrix never needs more than 2^m; this guards round-off cycling).
  int max_pivots = 10000;
};

/// Solution of one LCP.
struct LcpSolution {
  Eigen::VectorXd z;      ///< the complementary variable (impulses in the impact laws)
  Eigen::VectorXd w;      ///< w = A z + q (velocities in the impact laws)
  double residual = 0.0;  ///< |min(z, w)|_inf / scale: zero for an exact solution
  int candidates = 0;     ///< active sets tried (enumeration) or pivots + 1 (pivoting)
  LcpMethod method = LcpMethod::Automatic;  ///< the method actually used
};

/// Thrown when an LCP cannot be solved: A not positive definite on some principal block,
/// inconsistent sizes, non-finite data, or a residual above LcpOptions::residual_tolerance.
class LcpError : public NumericalError {
 public:
  using NumericalError::NumericalError;
};

/// Solves 0 <= z ⊥ A z + q >= 0 into `out`, reusing its storage (no allocation when the sizes
/// match the previous call and m <= 8). Throws LcpError on failure, never returns a wrong answer.
void solveLcp(const Eigen::Ref<const Eigen::MatrixXd>& A,
              const Eigen::Ref<const Eigen::VectorXd>& q, LcpSolution& out,
              const LcpOptions& options = {});

/// Convenience overload returning a fresh solution.
[[nodiscard]] LcpSolution solveLcp(const Eigen::Ref<const Eigen::MatrixXd>& A,
                                   const Eigen::Ref<const Eigen::VectorXd>& q,
                                   const LcpOptions& options = {});

[[nodiscard]] std::string toString(LcpMethod method);

}  // namespace impactkit::laws
