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

#include "lcp_enumeration.hpp"
#include "lcp_kernel.hpp"
#include "lcp_pivoting.hpp"
#include "lcp_residual.hpp"
#include "lcp_spd_block.hpp"

namespace impactkit::laws {
namespace {

using detail::clipAndCheckResidual;
using detail::enumerateActiveSets;
using detail::FlagActiveSet;
using detail::principalPivoting;
using detail::solveSpdBlock1;
using detail::solveSpdBlock2;
using detail::solveSpdBlock3;
using detail::throwNotPositiveDefinite;

// One candidate active set J of an LCP on raw column-major data,
// z_J = -A_JJ^-1 q_J, z = 0 off J, w = A z + q. Plain loops over caller-supplied scratch: for
// the sizes of the impact laws (m <= 8) the fixed costs of dynamic-size Eigen expressions (GEMV
// dispatch, blocked LLT) dominate the arithmetic. Blocks of size 1 to 3 use the closed forms of
// lcp_spd_block.hpp; larger blocks a Cholesky factor of the lower triangle (as Eigen's LLT). A
// block that is not positive definite throws. N > 0: the size at compile time (every loop
// unrolls); N = 0: the runtime size m.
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
  return std::string(enumName(method));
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
