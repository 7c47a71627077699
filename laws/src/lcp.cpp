#include "impactkit/laws/lcp.hpp"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <string>
#include <type_traits>
#include <vector>

#include "lcp_active_set.hpp"
#include "lcp_enumeration.hpp"
#include "lcp_kernel.hpp"
#include "lcp_pivoting.hpp"
#include "lcp_residual.hpp"

namespace impactkit::laws {
namespace {

using detail::ActiveSetSolver;
using detail::clipAndCheckResidual;
using detail::enumerateActiveSets;
using detail::FlagActiveSet;
using detail::principalPivoting;

// Enumeration is refused above this size even when asked for explicitly (2^24 candidates).
constexpr int kMaxForcedEnumerationSize = 24;

// The LCP solve proper, on scratch of at least m*m + m doubles, m ints and 2m bools. N > 0 is
// the size known at compile time (the small sizes of most impacts), N = 0 a runtime size.
template <int N>
double solveWithScratch(int m_runtime, const double* A, Eigen::Index lda, const double* q,
                        double* z, double* w, const LcpOptions& options, LcpMethod method,
                        int& candidates, double* scratch, int* index, bool* guess, bool* active) {
  const int m = N > 0 ? N : m_runtime;
  ActiveSetSolver<N> solver(m, A, lda, q, scratch, scratch + static_cast<std::ptrdiff_t>(m) * m,
                            index);
  double qscale = std::numeric_limits<double>::min();
  for (int i = 0; i < m; ++i) {
    guess[i] = q[i] < 0.0;
    qscale = std::max(qscale, std::abs(q[i]));
  }
  const double slack = options.feasibility_tolerance * qscale;

  if (method == LcpMethod::Enumeration) {
    candidates = enumerateActiveSets<N>(
        m, guess, active, [&](const bool* S) { return solver.evaluate(S, z, w); }, slack);
  } else {
    for (int i = 0; i < m; ++i) active[i] = guess[i];
    FlagActiveSet S{active};
    candidates = principalPivoting<N>(
        m, S, [&](const FlagActiveSet& s) { solver.evaluate(s.flags, z, w); }, z, w, slack,
        options.max_pivots);
  }
  return clipAndCheckResidual<N>(m, A, lda, q, z, w, qscale, options, method);
}

}  // namespace

namespace detail {

void throwNotPositiveDefinite(int k) {
  throw LcpError("LCP matrix is not positive definite on a principal block of size " +
                 std::to_string(k));
}

void throwPivotLimit(int max_pivots, int m) {
  throw LcpError("principal pivoting did not terminate within " + std::to_string(max_pivots) +
                 " pivots (size " + std::to_string(m) + ")");
}

void throwResidualTooLarge(double residual, double tolerance, int m, LcpMethod method) {
  throw LcpError("LCP solve failed: complementarity residual " + numberText(residual, 3) +
                 " exceeds tolerance " + numberText(tolerance) + " (size " + std::to_string(m) +
                 ", method " + toString(method) + ")");
}

LcpMethod resolveMethod(int m, const LcpOptions& options) {
  LcpMethod method = options.method;
  if (method == LcpMethod::Automatic) {
    method = m <= kMaxEnumerationSize ? LcpMethod::Enumeration : LcpMethod::PrincipalPivoting;
  }
  if (method == LcpMethod::Enumeration && m > kMaxForcedEnumerationSize) {
    throw LcpError("LCP of size " + std::to_string(m) + " is too large for enumeration (max " +
                   std::to_string(kMaxForcedEnumerationSize) + ")");
  }
  return method;
}

double solveLcpRaw(int m, const double* A, Eigen::Index lda, const double* q, double* z, double* w,
                   const LcpOptions& options, LcpMethod method, int& candidates) {
  if (m == 0) {
    candidates = 0;
    return 0.0;
  }
  if (m <= kSmallLcpCapacity) {  // stack scratch: no allocation
    std::array<double, kSmallLcpCapacity*(kSmallLcpCapacity + 1)> scratch;
    std::array<int, kSmallLcpCapacity> index;
    std::array<bool, 2 * kSmallLcpCapacity> flags;
    auto run = [&](auto size) {
      return solveWithScratch<decltype(size)::value>(m, A, lda, q, z, w, options, method,
                                                     candidates, scratch.data(), index.data(),
                                                     flags.data(), flags.data() + m);
    };
    switch (m) {  // compile-time sizes for the common small contact sets
      case 1:
        return run(std::integral_constant<int, 1>{});
      case 2:
        return run(std::integral_constant<int, 2>{});
      case 3:
        return run(std::integral_constant<int, 3>{});
      case 4:
        return run(std::integral_constant<int, 4>{});
      default:
        return run(std::integral_constant<int, 0>{});
    }
  }
  const auto n = static_cast<std::size_t>(m);
  std::vector<double> scratch(n * (n + 1));
  std::vector<int> index(n);
  std::unique_ptr<bool[]> flags(new bool[2 * n]);
  return solveWithScratch<0>(m, A, lda, q, z, w, options, method, candidates, scratch.data(),
                             index.data(), flags.get(), flags.get() + n);
}

}  // namespace detail

std::string toString(LcpMethod method) {
  switch (method) {
    case LcpMethod::Automatic:
      return "automatic";
    case LcpMethod::Enumeration:
      return "enumeration";
    case LcpMethod::PrincipalPivoting:
      return "principal-pivoting";
  }
  return "unknown";
}

void solveLcp(const Eigen::Ref<const Eigen::MatrixXd>& A,
              const Eigen::Ref<const Eigen::VectorXd>& q, LcpSolution& out,
              const LcpOptions& options) {
  const int m = static_cast<int>(q.size());
  if (A.rows() != m || A.cols() != m) {
    throw LcpError("LCP size mismatch: matrix is " + std::to_string(A.rows()) + "x" +
                   std::to_string(A.cols()) + ", vector has " + std::to_string(m) + " entries");
  }
  if (!A.allFinite() || !q.allFinite()) throw LcpError("LCP data contain NaN or Inf");
  out.z.resize(m);
  out.w.resize(m);
  if (m == 0) {
    out.residual = 0.0;
    out.candidates = 0;
    out.method = options.method;
    return;
  }
  out.method = detail::resolveMethod(m, options);
  out.residual = detail::solveLcpRaw(m, A.data(), A.outerStride(), q.data(), out.z.data(),
                                     out.w.data(), options, out.method, out.candidates);
}

LcpSolution solveLcp(const Eigen::Ref<const Eigen::MatrixXd>& A,
                     const Eigen::Ref<const Eigen::VectorXd>& q, const LcpOptions& options) {
  LcpSolution s;
  solveLcp(A, q, s, options);
  return s;
}

}  // namespace impactkit::laws
