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

#include "lcp_kernel.hpp"

namespace impactkit::laws {
namespace {

// Enumeration is refused above this size even when asked for explicitly (2^24 candidates).
constexpr int kMaxForcedEnumerationSize = 24;

[[noreturn]] void throwNotPositiveDefinite(int k) {
  throw LcpError("LCP matrix is not positive definite on a principal block of size " +
                 std::to_string(k));
}

// Solves candidate active sets J of the LCP: z_J = -A_JJ^-1 q_J, z = 0 off J, w = A z + q.
// Plain loops over raw column-major data and caller-supplied scratch: for the sizes of the
// impact laws (m <= 8) the fixed costs of dynamic-size Eigen expressions (GEMV dispatch, blocked
// LLT) dominate the arithmetic. Blocks of size 1 to 3 use closed forms (Cramer's rule / the
// adjugate, one division, positive definiteness by Sylvester's criterion); larger blocks a
// Cholesky factor of the lower triangle (as Eigen's LLT). A block that is not positive definite
// throws.
template <int N>
class ActiveSetSolver {
 public:
  // Scratch: block (m*m doubles), rhs (m doubles), index (m ints).
  ActiveSetSolver(int m, const double* A, Eigen::Index lda, const double* q, double* block,
                  double* rhs, int* index)
      : m_(N > 0 ? N : m), A_(A), lda_(lda), q_(q), L_(block), y_(rhs), index_(index) {}

  [[nodiscard]] double a(int i, int j) const { return A_[i + j * lda_]; }

  // Computes z and w for the active set {i : active[i]}; returns the largest sign violation
  // max(-z_J, -w_notJ, 0).
  double evaluate(const bool* active, double* z, double* w) {
    const int m = N > 0 ? N : m_;  // a compile-time N unrolls every loop below
    int k = 0;
    for (int i = 0; i < m; ++i) {
      z[i] = 0.0;
      if (active[i]) index_[k++] = i;
    }
    if (k == 1) {
      const int i = index_[0];
      const double d = a(i, i);
      if (!(d > 0.0)) throwNotPositiveDefinite(1);
      y_[0] = -q_[i] / d;
    } else if (k == 2) {
      const int i = index_[0];
      const int j = index_[1];
      const double aii = a(i, i);
      const double aji = a(j, i);
      const double ajj = a(j, j);
      const double det = aii * ajj - aji * aji;
      if (!(aii > 0.0) || !(det > 0.0)) throwNotPositiveDefinite(2);
      const double inv = 1.0 / det;
      y_[0] = (-q_[i] * ajj + q_[j] * aji) * inv;
      y_[1] = (-q_[j] * aii + q_[i] * aji) * inv;
    } else if (k == 3) {
      // Symmetric adjugate: one division. [a b c; b d e; c e f] from the lower triangle.
      const int i = index_[0];
      const int j = index_[1];
      const int l = index_[2];
      const double a0 = a(i, i), b0 = a(j, i), c0 = a(l, i);
      const double d0 = a(j, j), e0 = a(l, j), f0 = a(l, l);
      const double c00 = d0 * f0 - e0 * e0;
      const double c01 = c0 * e0 - b0 * f0;
      const double c02 = b0 * e0 - c0 * d0;
      const double c11 = a0 * f0 - c0 * c0;
      const double c12 = b0 * c0 - a0 * e0;
      const double c22 = a0 * d0 - b0 * b0;
      const double det = a0 * c00 + b0 * c01 + c0 * c02;
      if (!(a0 > 0.0) || !(c22 > 0.0) || !(det > 0.0)) throwNotPositiveDefinite(3);
      const double inv = -1.0 / det;
      const double qi = q_[i], qj = q_[j], ql = q_[l];
      y_[0] = (c00 * qi + c01 * qj + c02 * ql) * inv;
      y_[1] = (c01 * qi + c11 * qj + c12 * ql) * inv;
      y_[2] = (c02 * qi + c12 * qj + c22 * ql) * inv;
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

  candidates = 0;
  if (method == LcpMethod::Enumeration) {
    // Candidate b XOR guess for b = 0, 1, ...: the sign-pattern guess first, then all others.
    const std::uint64_t count = std::uint64_t{1} << m;
    double best = std::numeric_limits<double>::infinity();
    std::uint64_t best_b = 0;
    for (std::uint64_t b = 0; b < count; ++b) {
      for (int i = 0; i < m; ++i) active[i] = guess[i] != (((b >> i) & 1U) != 0U);
      ++candidates;
      const double v = solver.evaluate(active, z, w);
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
    if (best > slack) {  // no candidate within the slack: take the least infeasible, checked below
      for (int i = 0; i < m; ++i) active[i] = guess[i] != (((best_b >> i) & 1U) != 0U);
      solver.evaluate(active, z, w);
    }
  } else {
    for (int i = 0; i < m; ++i) active[i] = guess[i];
    for (;;) {
      ++candidates;
      solver.evaluate(active, z, w);
      int flip = -1;
      for (int i = 0; i < m; ++i) {
        if ((active[i] && z[i] < -slack) || (!active[i] && w[i] < -slack)) {
          flip = i;
          break;
        }
      }
      if (flip < 0) break;
      if (candidates > options.max_pivots) {
        throw LcpError("principal pivoting did not terminate within " +
                       std::to_string(options.max_pivots) + " pivots (size " + std::to_string(m) +
                       ")");
      }
      active[flip] = !active[flip];
    }
  }
  // Clip round-off on degenerate components, recompute w = A z + q in full (not trusting the
  // candidate's w_J = 0), and check the natural residual |min(z, w)|_inf against the problem
  // scale max(|q|_inf, |A|_max |z|_inf).
  double zmax = 0.0;
  double amax = 0.0;
  for (int i = 0; i < m; ++i) {
    z[i] = std::max(z[i], 0.0);
    zmax = std::max(zmax, z[i]);
    w[i] = q[i];
  }
  for (int j = 0; j < m; ++j) {
    const double zj = z[j];
    const double* Aj = A + j * lda;
    for (int i = 0; i < m; ++i) {
      amax = std::max(amax, std::abs(Aj[i]));
      w[i] += Aj[i] * zj;
    }
  }
  const double scale = std::max(qscale, amax * zmax);
  double residual = 0.0;
  for (int i = 0; i < m; ++i) residual = std::max(residual, std::abs(std::min(z[i], w[i])));
  residual /= scale;
  if (!(residual <= options.residual_tolerance)) {
    throw LcpError("LCP solve failed: complementarity residual " + detail::numberText(residual, 3) +
                   " exceeds tolerance " + detail::numberText(options.residual_tolerance) +
                   " (size " + std::to_string(m) + ", method " + toString(method) + ")");
  }
  return residual;
}

}  // namespace

namespace detail {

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
