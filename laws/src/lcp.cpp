#include "impactkit/laws/lcp.hpp"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>

namespace impactkit::laws {
namespace {

// Problems up to this size run on fixed-capacity (stack) Eigen storage: no heap allocation.
constexpr int kStaticCapacity = 8;
// Enumeration is refused above this size even when asked for explicitly (2^24 candidates).
constexpr int kMaxForcedEnumerationSize = 24;

// Solves one candidate active set J of the LCP, with storage of capacity MaxN.
template <int MaxN>
class ActiveSetSolver {
 public:
  using Mat = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::ColMajor, MaxN, MaxN>;
  using Vec = Eigen::Matrix<double, Eigen::Dynamic, 1, Eigen::ColMajor, MaxN, 1>;
  using Mask = Eigen::Array<bool, Eigen::Dynamic, 1, Eigen::ColMajor, MaxN, 1>;

  ActiveSetSolver(const Eigen::Ref<const Eigen::MatrixXd>& A,
                  const Eigen::Ref<const Eigen::VectorXd>& q)
      : A_(A), q_(q), m_(static_cast<int>(q.size())), index_(m_) {}

  // Computes z (zero off J, z_J = -A_JJ^-1 q_J) and w = A z + q into z, w; returns the largest
  // sign violation max(-z_J, -w_notJ, 0).
  double evaluate(const Mask& active, Eigen::VectorXd& z, Eigen::VectorXd& w) {
    int k = 0;
    for (int i = 0; i < m_; ++i) {
      if (active(i)) index_(k++) = i;
    }
    z.setZero();
    if (k > 0) {
      block_.resize(k, k);
      rhs_.resize(k);
      for (int a = 0; a < k; ++a) {
        rhs_(a) = -q_(index_(a));
        for (int b = 0; b < k; ++b) {
          block_(a, b) = A_(index_(a), index_(b));
        }
      }
      Eigen::LLT<Mat> llt(block_);
      if (llt.info() != Eigen::Success) {
        throw LcpError("LCP matrix is not positive definite on a principal block of size " +
                       std::to_string(k));
      }
      rhs_ = llt.solve(rhs_);
      for (int a = 0; a < k; ++a) z(index_(a)) = rhs_(a);
    }
    w = q_;
    for (int a = 0; a < k; ++a) {
      const int j = index_(a);
      w += A_.col(j) * z(j);
    }
    double violation = 0.0;
    for (int i = 0; i < m_; ++i) {
      violation = std::max(violation, active(i) ? -z(i) : -w(i));
    }
    return violation;
  }

 private:
  const Eigen::Ref<const Eigen::MatrixXd>& A_;
  const Eigen::Ref<const Eigen::VectorXd>& q_;
  int m_;
  Mat block_;
  Vec rhs_;
  Eigen::Matrix<int, Eigen::Dynamic, 1, Eigen::ColMajor, MaxN, 1> index_;
};

double problemScale(const Eigen::Ref<const Eigen::MatrixXd>& A,
                    const Eigen::Ref<const Eigen::VectorXd>& q, const Eigen::VectorXd& z) {
  const double qs = q.size() ? q.cwiseAbs().maxCoeff() : 0.0;
  const double zs = z.size() ? A.cwiseAbs().maxCoeff() * z.cwiseAbs().maxCoeff() : 0.0;
  return std::max({qs, zs, std::numeric_limits<double>::min()});
}

template <int MaxN>
void solveWithCapacity(const Eigen::Ref<const Eigen::MatrixXd>& A,
                       const Eigen::Ref<const Eigen::VectorXd>& q, LcpSolution& out,
                       const LcpOptions& options, LcpMethod method) {
  using Solver = ActiveSetSolver<MaxN>;
  const int m = static_cast<int>(q.size());
  Solver solver(A, q);
  typename Solver::Mask guess(m);
  for (int i = 0; i < m; ++i) guess(i) = q(i) < 0.0;
  const double qscale = std::max(q.cwiseAbs().maxCoeff(), std::numeric_limits<double>::min());
  const double slack = options.feasibility_tolerance * qscale;

  out.method = method;
  if (method == LcpMethod::Enumeration) {
    // Candidate b XOR guess for b = 0, 1, ...: the sign-pattern guess first, then all others.
    const std::uint64_t count = std::uint64_t{1} << m;
    double best = std::numeric_limits<double>::infinity();
    std::uint64_t best_b = 0;
    typename Solver::Mask active(m);
    out.candidates = 0;
    for (std::uint64_t b = 0; b < count; ++b) {
      for (int i = 0; i < m; ++i) active(i) = guess(i) != (((b >> i) & 1U) != 0U);
      ++out.candidates;
      const double v = solver.evaluate(active, out.z, out.w);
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
      for (int i = 0; i < m; ++i) active(i) = guess(i) != (((best_b >> i) & 1U) != 0U);
      solver.evaluate(active, out.z, out.w);
    }
  } else {
    typename Solver::Mask active = guess;
    out.candidates = 0;
    for (;;) {
      ++out.candidates;
      solver.evaluate(active, out.z, out.w);
      int flip = -1;
      for (int i = 0; i < m; ++i) {
        if ((active(i) && out.z(i) < -slack) || (!active(i) && out.w(i) < -slack)) {
          flip = i;
          break;
        }
      }
      if (flip < 0) break;
      if (out.candidates > options.max_pivots) {
        throw LcpError("principal pivoting did not terminate within " +
                       std::to_string(options.max_pivots) + " pivots (size " + std::to_string(m) +
                       ")");
      }
      active(flip) = !active(flip);
    }
  }
  // Clip round-off on degenerate components, recompute w = A z + q, and check the residual.
  out.z = out.z.cwiseMax(0.0);
  out.w.noalias() = A * out.z;
  out.w += q;
  const double scale = problemScale(A, q, out.z);
  out.residual = out.z.cwiseMin(out.w).cwiseAbs().maxCoeff() / scale;
  if (!(out.residual <= options.residual_tolerance)) {
    throw LcpError("LCP solve failed: complementarity residual " + std::to_string(out.residual) +
                   " exceeds tolerance " + std::to_string(options.residual_tolerance) + " (size " +
                   std::to_string(m) + ", method " + toString(method) + ")");
  }
}

}  // namespace

std::string toString(LcpMethod method) {
  switch (method) {
    case LcpMethod::Automatic: return "automatic";
    case LcpMethod::Enumeration: return "enumeration";
    case LcpMethod::PrincipalPivoting: return "principal-pivoting";
  }
  return "unknown";
}

void solveLcp(const Eigen::Ref<const Eigen::MatrixXd>& A, const Eigen::Ref<const Eigen::VectorXd>& q,
              LcpSolution& out, const LcpOptions& options) {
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
  LcpMethod method = options.method;
  if (method == LcpMethod::Automatic) {
    method = m <= kMaxEnumerationSize ? LcpMethod::Enumeration : LcpMethod::PrincipalPivoting;
  }
  if (method == LcpMethod::Enumeration && m > kMaxForcedEnumerationSize) {
    throw LcpError("LCP of size " + std::to_string(m) + " is too large for enumeration (max " +
                   std::to_string(kMaxForcedEnumerationSize) + ")");
  }
  if (m <= kStaticCapacity) {
    solveWithCapacity<kStaticCapacity>(A, q, out, options, method);
  } else {
    solveWithCapacity<Eigen::Dynamic>(A, q, out, options, method);
  }
}

LcpSolution solveLcp(const Eigen::Ref<const Eigen::MatrixXd>& A,
                     const Eigen::Ref<const Eigen::VectorXd>& q, const LcpOptions& options) {
  LcpSolution s;
  solveLcp(A, q, s, options);
  return s;
}

}  // namespace impactkit::laws
