#include "impactkit/proofs_checks/robustness_margin.hpp"

#include <Eigen/SVD>
#include <IpIpoptApplication.hpp>
#include <IpTNLP.hpp>

#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>
#include <vector>

#include "impactkit/proofs_checks/linear_pieces.hpp"
#include "impactkit/proofs_checks/study_interrupted.hpp"

namespace impactkit::proofs_checks {
namespace {

using Ipopt::Index;
using Ipopt::Number;

constexpr Number kInfinity = 2e19;  // Ipopt's default nlp_upper_bound_inf is 1e19

// N_P(eps) = N0 + sum_i eps_i N_i in the L_G coordinates, where |S_P|_{G^-1} = ||N_P||_2.
struct AffineNormalisedPiece {
  PieceKey key;
  Eigen::MatrixXd N0;
  std::vector<Eigen::MatrixXd> N;
  [[nodiscard]] Eigen::MatrixXd at(const Eigen::VectorXd& eps) const {
    Eigen::MatrixXd out = N0;
    for (std::size_t i = 0; i < N.size(); ++i) out += eps(static_cast<Eigen::Index>(i)) * N[i];
    return out;
  }
  [[nodiscard]] bool dependsOnRestitution() const {
    for (const auto& Ni : N) {
      if (Ni.norm() > 1e-12 * (1.0 + N0.norm())) return true;
    }
    return false;
  }
};

double maxNormOverBox(const AffineNormalisedPiece& piece) {
  const auto m = static_cast<int>(piece.N.size());
  double best = 0.0;
  Eigen::VectorXd e(m);
  for (unsigned mask = 0; mask < (1u << m); ++mask) {
    for (int i = 0; i < m; ++i) e(i) = (mask >> i) & 1u ? 1.0 : 0.0;
    best = std::max(best, Eigen::JacobiSVD<Eigen::MatrixXd>(piece.at(e)).singularValues()(0));
  }
  return best;
}

AffineNormalisedPiece normalisedPiece(const CertificationProblem& problem, const PieceKey& key) {
  const AffinePieceMap S = affinePieceMap(problem.G(), problem.law().kind, key);
  const Eigen::MatrixXd L = problem.delassusFactor().matrixL();
  auto normalise = [&](const Eigen::MatrixXd& A) -> Eigen::MatrixXd {
    return problem.delassusFactor().matrixL().solve(A * L);
  };
  AffineNormalisedPiece p;
  p.key = key;
  p.N0 = normalise(S.S0);
  for (const auto& Si : S.S_eps) p.N.push_back(normalise(Si));
  return p;
}

// The one TNLP of both margin searches: the projection
//     min 1/2 |e - eps|^2  over x = (e, extra),  0 <= e <= 1,  extra free,
// subject to constraints g_l <= g(x) <= g_u that a derived problem supplies, with a dense
// Jacobian and a dense Lagrangian Hessian (both problems are tiny: n <= 2m, m contacts).
class ProjectionNlp : public Ipopt::TNLP {
 public:
  ProjectionNlp(Eigen::VectorXd eps, Eigen::VectorXd start, Index constraints)
      : eps_(std::move(eps)), start_(std::move(start)), constraints_(constraints) {}

  bool get_nlp_info(Index& n, Index& m, Index& nnz_jac_g, Index& nnz_h_lag,
                    IndexStyleEnum& index_style) override {
    n = variables();
    m = constraints_;
    nnz_jac_g = n * m;            // dense, row-major
    nnz_h_lag = n * (n + 1) / 2;  // dense lower triangle
    index_style = C_STYLE;
    return true;
  }
  bool get_bounds_info(Index n, Number* x_l, Number* x_u, Index, Number* g_l,
                       Number* g_u) override {
    for (Index i = 0; i < n; ++i) {
      x_l[i] = i < dim() ? 0.0 : -kInfinity;
      x_u[i] = i < dim() ? 1.0 : kInfinity;
    }
    constraintBounds(g_l, g_u);
    return true;
  }
  bool get_starting_point(Index n, bool, Number* x, bool, Number*, Number*, Index, bool,
                          Number*) override {
    for (Index i = 0; i < n; ++i) x[i] = start_(i);
    return true;
  }
  bool eval_f(Index, const Number* x, bool, Number& f) override {
    f = 0.5 * (e(x) - eps_).squaredNorm();
    return true;
  }
  bool eval_grad_f(Index n, const Number* x, bool, Number* grad) override {
    for (Index i = 0; i < n; ++i) grad[i] = i < dim() ? x[i] - eps_(i) : 0.0;
    return true;
  }
  bool eval_g(Index, const Number* x, bool, Index, Number* g) override {
    constraintValues(x, g);
    return true;
  }
  bool eval_jac_g(Index n, const Number* x, bool, Index m, Index, Index* iRow, Index* jCol,
                  Number* values) override {
    if (values == nullptr) {
      for (Index k = 0; k < m; ++k) {
        for (Index i = 0; i < n; ++i) {
          iRow[k * n + i] = k;
          jCol[k * n + i] = i;
        }
      }
      return true;
    }
    constraintJacobian(x, values);
    return true;
  }
  // Lagrangian Hessian: obj_factor on the e-block diagonal (the objective's) plus the
  // constraints' part, sum_k lambda_k d2 g_k, from the derived problem.
  bool eval_h(Index n, const Number* x, bool, Number obj_factor, Index, const Number* lambda, bool,
              Index, Index* iRow, Index* jCol, Number* values) override {
    if (values == nullptr) {
      Index k = 0;
      for (Index i = 0; i < n; ++i) {
        for (Index j = 0; j <= i; ++j, ++k) {
          iRow[k] = i;
          jCol[k] = j;
        }
      }
      return true;
    }
    Eigen::MatrixXd H = constraintHessian(x, lambda);
    H.diagonal().head(dim()).array() += obj_factor;
    Index k = 0;
    for (Index i = 0; i < n; ++i) {
      for (Index j = 0; j <= i; ++j, ++k) values[k] = H(i, j);
    }
    return true;
  }
  void finalize_solution(Ipopt::SolverReturn status, Index n, const Number* x, const Number*,
                         const Number*, Index, const Number*, const Number*, Number,
                         const Ipopt::IpoptData*, Ipopt::IpoptCalculatedQuantities*) override {
    status_ = status;
    solution_ = Eigen::Map<const Eigen::VectorXd>(x, n);
  }
  [[nodiscard]] Ipopt::SolverReturn status() const { return status_; }
  /// The restitution part e of the solution.
  [[nodiscard]] Eigen::VectorXd restitution() const { return solution_.head(dim()); }

 protected:
  [[nodiscard]] Index dim() const { return static_cast<Index>(eps_.size()); }
  [[nodiscard]] Index variables() const { return static_cast<Index>(start_.size()); }
  [[nodiscard]] Eigen::VectorXd e(const Number* x) const {
    return Eigen::Map<const Eigen::VectorXd>(x, dim());
  }
  virtual void constraintBounds(Number* g_l, Number* g_u) const = 0;
  virtual void constraintValues(const Number* x, Number* g) const = 0;
  /// Row-major, constraints x variables.
  virtual void constraintJacobian(const Number* x, Number* values) const = 0;
  /// sum_k lambda_k d2 g_k(x), variables x variables (only the lower triangle is read).
  [[nodiscard]] virtual Eigen::MatrixXd constraintHessian(const Number* x,
                                                          const Number* lambda) const = 0;

 private:
  Eigen::VectorXd eps_;
  Eigen::VectorXd start_;
  Index constraints_;
  Ipopt::SolverReturn status_ = Ipopt::INTERNAL_ERROR;
  Eigen::VectorXd solution_;
};

// min 1/2 |e - eps|^2  s.t.  |y|^2 = 1,  |N(e) y|^2 >= target;  x = (e, y), 0 <= e <= 1.
class BreakMonotonicityNlp : public ProjectionNlp {
 public:
  BreakMonotonicityNlp(const AffineNormalisedPiece& piece, Eigen::VectorXd eps,
                       Eigen::VectorXd start, double target)
      : ProjectionNlp(std::move(eps), std::move(start), 2), piece_(piece), target_(target) {}

 private:
  void constraintBounds(Number* g_l, Number* g_u) const override {
    g_l[0] = g_u[0] = 1.0;
    g_l[1] = target_;
    g_u[1] = kInfinity;
  }
  void constraintValues(const Number* x, Number* g) const override {
    g[0] = y(x).squaredNorm();
    g[1] = (piece_.at(e(x)) * y(x)).squaredNorm();
  }
  void constraintJacobian(const Number* x, Number* values) const override {
    const Index n = variables();
    const Eigen::VectorXd yy = y(x);
    const Eigen::MatrixXd N = piece_.at(e(x));
    const Eigen::VectorXd r = N * yy;
    // d|y|^2 = 2 y; d|N y|^2/de_i = 2 r^T N_i y; d|N y|^2/dy = 2 N^T r.
    for (Index i = 0; i < dim(); ++i) {
      values[i] = 0.0;
      values[dim() + i] = 2.0 * yy(i);
      values[n + i] = 2.0 * r.dot(piece_.N[static_cast<std::size_t>(i)] * yy);
    }
    const Eigen::VectorXd gy = 2.0 * N.transpose() * r;
    for (Index i = 0; i < dim(); ++i) values[n + dim() + i] = gy(i);
  }
  // With r = N(e) y and A = [N_1 y, ..., N_m y] (= dr/de):
  // d2|y|^2 = 2 I on y; d2|N y|^2 = 2 [A^T A, A^T N + R; (A^T N + R)^T, N^T N] with
  // R_ij = (N_i^T r)_j (r is bilinear in (e, y), so d2 r / de dy = N_i is the only curvature).
  Eigen::MatrixXd constraintHessian(const Number* x, const Number* lambda) const override {
    const Index d = dim();
    const Eigen::VectorXd yy = y(x);
    const Eigen::MatrixXd N = piece_.at(e(x));
    const Eigen::VectorXd r = N * yy;
    Eigen::MatrixXd A(d, d), R(d, d);
    for (Index i = 0; i < d; ++i) {
      const auto& Ni = piece_.N[static_cast<std::size_t>(i)];
      A.col(i) = Ni * yy;
      R.row(i) = (Ni.transpose() * r).transpose();
    }
    Eigen::MatrixXd H = Eigen::MatrixXd::Zero(2 * d, 2 * d);
    H.topLeftCorner(d, d) = 2.0 * lambda[1] * A.transpose() * A;
    H.bottomLeftCorner(d, d) = 2.0 * lambda[1] * (A.transpose() * N + R).transpose();
    H.bottomRightCorner(d, d) =
        2.0 * lambda[0] * Eigen::MatrixXd::Identity(d, d) + 2.0 * lambda[1] * N.transpose() * N;
    return H;
  }
  [[nodiscard]] Eigen::VectorXd y(const Number* x) const {
    return Eigen::Map<const Eigen::VectorXd>(x + dim(), dim());
  }
  const AffineNormalisedPiece& piece_;
  double target_;
};

// One cut: |N_P(e) y|^2 <= 1, convex in e.
struct Cut {
  AffineNormalisedPiece piece;
  Eigen::VectorXd y;
};

// min 1/2 |e - eps|^2  s.t.  every cut,  0 <= e <= 1: a convex QCQP (x = e).
class RestoreMonotonicityNlp : public ProjectionNlp {
 public:
  RestoreMonotonicityNlp(const std::vector<Cut>& cuts, Eigen::VectorXd eps, Eigen::VectorXd start)
      : ProjectionNlp(std::move(eps), std::move(start), static_cast<Index>(cuts.size())),
        cuts_(cuts) {}

 private:
  void constraintBounds(Number* g_l, Number* g_u) const override {
    for (std::size_t k = 0; k < cuts_.size(); ++k) {
      g_l[k] = -kInfinity;
      g_u[k] = 1.0;
    }
  }
  void constraintValues(const Number* x, Number* g) const override {
    const Eigen::VectorXd ee = e(x);
    for (std::size_t k = 0; k < cuts_.size(); ++k) {
      g[k] = (cuts_[k].piece.at(ee) * cuts_[k].y).squaredNorm();
    }
  }
  void constraintJacobian(const Number* x, Number* values) const override {
    const Index n = dim();
    const Eigen::VectorXd ee = e(x);
    for (std::size_t k = 0; k < cuts_.size(); ++k) {
      const auto& c = cuts_[k];
      const Eigen::VectorXd r = c.piece.at(ee) * c.y;
      for (Index i = 0; i < n; ++i) {
        values[static_cast<Index>(k) * n + i] =
            2.0 * r.dot(c.piece.N[static_cast<std::size_t>(i)] * c.y);
      }
    }
  }
  // sum_k lambda_k 2 A_k^T A_k, A_k = [N_k1 y_k, ...] (constant: each cut is a convex quadratic
  // in e).
  Eigen::MatrixXd constraintHessian(const Number*, const Number* lambda) const override {
    const Index n = dim();
    Eigen::MatrixXd H = Eigen::MatrixXd::Zero(n, n);
    for (std::size_t c = 0; c < cuts_.size(); ++c) {
      const auto& cut = cuts_[c];
      Eigen::MatrixXd A(n, n);
      for (Index i = 0; i < n; ++i) A.col(i) = cut.piece.N[static_cast<std::size_t>(i)] * cut.y;
      H += 2.0 * lambda[c] * A.transpose() * A;
    }
    return H;
  }
  const std::vector<Cut>& cuts_;
};

Ipopt::SmartPtr<Ipopt::IpoptApplication> makeIpopt(const MarginOptions& o) {
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app = IpoptApplicationFactory();
  app->Options()->SetIntegerValue("print_level", 0);
  app->Options()->SetStringValue("sb", "yes");  // no banner
  // Exact Hessians are supplied; Ipopt must not relax the bounds (its default relaxes them by
  // 1e-8, which would let |N y|^2 <= 1 end at 1 + 1e-8, beyond the verdict's tolerance).
  app->Options()->SetNumericValue("bound_relax_factor", 0.0);
  app->Options()->SetNumericValue("tol", o.ipopt_tolerance);
  app->Options()->SetIntegerValue("max_iter", o.ipopt_max_iterations);
  if (app->Initialize() != Ipopt::Solve_Succeeded) {
    throw std::runtime_error("robustness margin: Ipopt failed to initialise");
  }
  return app;
}

bool succeeded(Ipopt::SolverReturn s) {
  return s == Ipopt::SUCCESS || s == Ipopt::STOP_AT_ACCEPTABLE_POINT;
}

// Unit y in the L_G coordinates from a worst gamma direction d = L v: v = L^-1 d, normalised.
Eigen::VectorXd normalisedDirection(const CertificationProblem& problem, const Eigen::VectorXd& d) {
  Eigen::VectorXd y = problem.delassusFactor().matrixL().solve(d);
  return y / y.norm();
}

RobustnessMargin breakMonotonicity(const CertificationProblem& problem, const MarginOptions& o,
                                   RegionInteriorSolver& solver) {
  RobustnessMargin r;
  r.direction = "to_non_monotone";
  const Eigen::VectorXd eps = problem.law().restitution;
  const Eigen::Index m = eps.size();
  auto app = makeIpopt(o);
  std::mt19937_64 rng(o.seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::normal_distribution<double> gauss(0.0, 1.0);
  const double target = (1.0 + o.threshold) * (1.0 + o.threshold);
  ExactCertificateOptions exact = o.exact;
  exact.compute_Z = false;
  exact.build_counterexample = false;
  r.distance = std::numeric_limits<double>::infinity();
  for (const auto& J : problem.closedSets()) {
    for (const auto& key : enumeratePieceKeys(problem.law().kind, J)) {
      const AffineNormalisedPiece piece = normalisedPiece(problem, key);
      // ||N_P(e)|| is convex in e (a norm of an affine map), so its maximum over the box
      // [0, 1]^m is at a vertex: a piece that stays <= 1 + threshold at every vertex can never
      // break monotonicity, and needs no (locally infeasible, slow) Ipopt solve.
      if (!piece.dependsOnRestitution() || maxNormOverBox(piece) <= 1.0 + o.threshold) {
        ++r.pieces_pruned;
        continue;
      }
      for (int s = 0; s < o.starts; ++s) {
        throwIfStopped(o.stop, "robustness margin");
        Eigen::VectorXd start(2 * m);
        if (s == 0) {
          // From eps along the piece's current worst direction.
          const Eigen::JacobiSVD<Eigen::MatrixXd> svd(piece.at(eps), Eigen::ComputeFullV);
          start << eps, svd.matrixV().col(0);
        } else {
          for (Eigen::Index i = 0; i < m; ++i) start(i) = unit(rng);
          Eigen::VectorXd y(m);
          for (Eigen::Index i = 0; i < m; ++i) y(i) = gauss(rng);
          start.tail(m) = y / y.norm();
        }
        Ipopt::SmartPtr<BreakMonotonicityNlp> nlp =
            new BreakMonotonicityNlp(piece, eps, start, target);
        app->OptimizeTNLP(Ipopt::SmartPtr<Ipopt::TNLP>(GetRawPtr(nlp)));
        ++r.ipopt_solves;
        if (nlp->status() == Ipopt::LOCAL_INFEASIBILITY) {
          ++r.ipopt_infeasible;  // this piece cannot exceed 1 near the start: a result
          continue;
        }
        if (!succeeded(nlp->status())) {
          ++r.ipopt_failures;
          continue;
        }
        const Eigen::VectorXd e = nlp->restitution().cwiseMax(0.0).cwiseMin(1.0);
        const double distance = (e - eps).norm();
        if (distance >= r.distance) continue;
        // Verification: the exact certificate at e must say "not monotone".
        const auto cert = certifyExactly(problem.withRestitution(e), solver, exact);
        if (cert.monotone) continue;
        r.found = true;
        r.distance = distance;
        r.restitution = e;
        r.L_S_at_restitution = cert.L_S;
        r.piece = cert.pieces[static_cast<std::size_t>(cert.worst_S)].label;
      }
    }
  }
  if (!r.found) r.distance = 0.0;
  return r;
}

RobustnessMargin restoreMonotonicity(const CertificationProblem& problem, const MarginOptions& o,
                                     RegionInteriorSolver& solver) {
  RobustnessMargin r;
  r.direction = "to_monotone";
  const Eigen::VectorXd eps = problem.law().restitution;
  auto app = makeIpopt(o);
  ExactCertificateOptions exact = o.exact;
  exact.compute_Z = false;
  exact.build_counterexample = false;
  std::vector<Cut> cuts;
  auto addCuts = [&](const ExactCertificate& cert) {
    for (const auto& p : cert.pieces) {
      if (p.norm_S > 1.0 + exact.monotonicity_tolerance) {
        cuts.push_back(
            {normalisedPiece(problem, p.key), normalisedDirection(problem, p.worst_direction)});
      }
    }
  };
  addCuts(certifyExactly(problem, solver, exact));
  Eigen::VectorXd start = eps;
  for (int round = 0; round < o.max_rounds; ++round) {
    throwIfStopped(o.stop, "robustness margin");
    Ipopt::SmartPtr<RestoreMonotonicityNlp> nlp = new RestoreMonotonicityNlp(cuts, eps, start);
    app->OptimizeTNLP(Ipopt::SmartPtr<Ipopt::TNLP>(GetRawPtr(nlp)));
    ++r.ipopt_solves;
    if (!succeeded(nlp->status())) {
      ++r.ipopt_failures;
      break;
    }
    const Eigen::VectorXd e = nlp->restitution().cwiseMax(0.0).cwiseMin(1.0);
    const auto cert = certifyExactly(problem.withRestitution(e), solver, exact);
    if (cert.monotone) {
      r.found = true;
      r.distance = (e - eps).norm();
      r.restitution = e;
      r.L_S_at_restitution = cert.L_S;
      // The cut that binds: the one whose norm at e is closest to 1.
      double best = -1.0;
      for (const auto& c : cuts) {
        const double v = (c.piece.at(e) * c.y).norm();
        if (v > best) {
          best = v;
          r.piece = c.piece.key.label(problem.law().kind);
        }
      }
      return r;
    }
    addCuts(cert);
    start = e;
  }
  return r;
}

}  // namespace

RobustnessMargin robustnessMargin(const CertificationProblem& problem,
                                  const MarginOptions& options) {
  if (options.starts < 1) throw std::invalid_argument("margin starts: must be >= 1");
  if (!(options.threshold > 0.0)) throw std::invalid_argument("margin threshold: must be > 0");
  RegionInteriorSolver solver(options.exact.region);
  ExactCertificateOptions exact = options.exact;
  exact.compute_Z = false;
  exact.build_counterexample = false;
  const bool monotone = certifyExactly(problem, solver, exact).monotone;
  return monotone ? breakMonotonicity(problem, options, solver)
                  : restoreMonotonicity(problem, options, solver);
}

}  // namespace impactkit::proofs_checks
