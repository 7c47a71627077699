#include "impactkit/core/model/validation.hpp"

#include <fmt/format.h>
#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <limits>

namespace impactkit::core {
namespace {

void requireFinite(const std::string& field, const Eigen::Ref<const Eigen::MatrixXd>& A) {
  for (Eigen::Index i = 0; i < A.rows(); ++i) {
    for (Eigen::Index j = 0; j < A.cols(); ++j) {
      if (!std::isfinite(A(i, j))) {
        throw ValidationError(field, fmt::format("entry ({}, {}) is not finite", i, j));
      }
    }
  }
}

void requireShape(const std::string& field, const Eigen::Ref<const Eigen::MatrixXd>& A,
                  Eigen::Index rows, Eigen::Index cols) {
  if (A.rows() != rows || A.cols() != cols) {
    throw ValidationError(field,
                          fmt::format("is {}x{}, expected {}x{}", A.rows(), A.cols(), rows, cols));
  }
}

void requireSymmetric(const std::string& field, const Eigen::MatrixXd& A, double tol) {
  const double scale = A.cwiseAbs().maxCoeff();
  const double asym = (A - A.transpose()).cwiseAbs().maxCoeff();
  if (asym > tol * scale) {
    throw ValidationError(
        field, fmt::format("not symmetric (|A - A^T|_max = {:.3g}, relative {:.3g} > {:.1g})", asym,
                           asym / scale, tol));
  }
}

/// Every nonzero entry in [lo, hi] in magnitude (subnormal and tiny entries, huge ones).
void requireScale(const std::string& field, const Eigen::Ref<const Eigen::MatrixXd>& A, double lo,
                  double hi) {
  for (Eigen::Index i = 0; i < A.rows(); ++i) {
    for (Eigen::Index j = 0; j < A.cols(); ++j) {
      const double a = std::abs(A(i, j));
      if (a == 0.0 || (a >= lo && a <= hi)) continue;
      throw ValidationError(
          field, fmt::format("entry ({}, {}) = {:.3g} is {} (nonzero entries must have magnitude "
                             "in [{:.0e}, {:.0e}]; rescale the units)",
                             i, j, A(i, j), a < lo ? "too small" : "too large", lo, hi));
    }
  }
}

/// The 2-norm condition number of a symmetric positive definite matrix.
double conditionNumber(const Eigen::MatrixXd& A) {
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(A, Eigen::EigenvaluesOnly);
  const auto& ev = eig.eigenvalues();
  if (ev.size() == 0) return 1.0;
  const double lo = ev.minCoeff(), hi = ev.maxCoeff();
  if (!(lo > 0.0)) return std::numeric_limits<double>::infinity();
  return hi / lo;
}

void requireConditioned(const std::string& field, const std::string& what, const Eigen::MatrixXd& A,
                        double bound) {
  const double cond = conditionNumber(A);
  if (!(cond <= bound)) {
    throw ValidationError(
        field, fmt::format("{}condition number {:.3g} exceeds {:.0e} (ill-conditioned: solves with "
                           "it lose about {:.0f} of the 16 significant digits)",
                           what, cond, bound, std::min(16.0, std::log10(cond))));
  }
}

bool positiveDefinite(const Eigen::MatrixXd& A) {
  if (A.rows() == 0) return true;
  const Eigen::LLT<Eigen::MatrixXd> llt(A);
  return llt.info() == Eigen::Success;
}

void requireState(const std::string& field, const InitialState& s, int f) {
  if (s.q0.size() != f) {
    throw ValidationError(field + ".q0",
                          fmt::format("has {} entries, expected {}", s.q0.size(), f));
  }
  if (s.u0.size() != f) {
    throw ValidationError(field + ".u0",
                          fmt::format("has {} entries, expected {}", s.u0.size(), f));
  }
  requireFinite(field + ".q0", s.q0);
  requireFinite(field + ".u0", s.u0);
}

/// The energies of a state, or of the difference of two (V of eq. 47), must be finite: an
/// initial state whose 1/2 q^T K q or 1/2 u^T M u overflows cannot be simulated in double
/// precision (every force K q, every V and every energy balance is Inf or NaN from t = 0 on).
/// `field` is the state's name (master, slave); the message names q0 for the potential part, u0
/// for the kinetic part, and `what` says which quantity overflowed.
void requireFiniteEnergy(const std::string& field, const SystemDescription& s,
                         const Eigen::VectorXd& q, const Eigen::VectorXd& u,
                         const std::string& what, const char* qs, const char* us) {
  const double potential = 0.5 * q.dot(s.K * q);
  const double kinetic = 0.5 * u.dot(s.M * u);
  if (!std::isfinite(potential)) {
    throw ValidationError(
        field + ".q0",
        fmt::format("{} overflows: 1/2 {}^T K {} = {} with |{}|_inf = {:.3g} (too large for double "
                    "precision)",
                    what, qs, qs, potential, qs, q.lpNorm<Eigen::Infinity>()));
  }
  if (!std::isfinite(kinetic)) {
    throw ValidationError(
        field + ".u0",
        fmt::format("{} overflows: 1/2 {}^T M {} = {} with |{}|_inf = {:.3g} (too large for double "
                    "precision)",
                    what, us, us, kinetic, us, u.lpNorm<Eigen::Infinity>()));
  }
  if (!std::isfinite(potential + kinetic)) {
    throw ValidationError(field + ".q0", fmt::format("{} overflows: {} + {} (too large for "
                                                     "double precision)",
                                                     what, potential, kinetic));
  }
}

}  // namespace

void validate(const SystemDescription& s, const ValidationOptions& options) {
  const auto f = s.M.rows();
  if (f == 0) throw ValidationError("M", "is empty");
  if (f > options.max_dofs) {
    throw ValidationError(
        "M",
        fmt::format("{} degrees of freedom, above the limit of {} (ValidationOptions::max_dofs)", f,
                    options.max_dofs));
  }
  requireShape("M", s.M, f, f);
  requireShape("C", s.C, f, f);
  requireShape("K", s.K, f, f);
  if (s.W.rows() != f) {
    throw ValidationError(
        "W", fmt::format("has {} rows, expected {} (one per degree of freedom)", s.W.rows(), f));
  }
  const auto m = s.W.cols();
  if (m == 0) throw ValidationError("W", "has no columns (no contacts)");
  if (m > f) {
    throw ValidationError(
        "W", fmt::format("has {} columns for {} degrees of freedom: cannot have full column rank",
                         m, f));
  }
  if (s.g_r.size() != m) {
    throw ValidationError(
        "g_r", fmt::format("has {} entries, expected {} (one per contact)", s.g_r.size(), m));
  }
  requireFinite("M", s.M);
  requireFinite("C", s.C);
  requireFinite("K", s.K);
  requireFinite("W", s.W);
  requireFinite("g_r", s.g_r);
  requireScale("M", s.M, options.min_entry, options.max_entry);
  requireScale("C", s.C, options.min_entry, options.max_entry);
  requireScale("K", s.K, options.min_entry, options.max_entry);
  requireScale("W", s.W, options.min_entry, options.max_entry);
  requireSymmetric("M", s.M, options.symmetry_tolerance);
  requireSymmetric("K", s.K, options.symmetry_tolerance);
  if (!positiveDefinite(s.M)) throw ValidationError("M", "not positive definite");
  if (!positiveDefinite(s.K)) throw ValidationError("K", "not positive definite");
  const Eigen::MatrixXd C_sym = 0.5 * (s.C + s.C.transpose());
  if (!s.allow_undamped) {
    if (!positiveDefinite(C_sym)) {
      throw ValidationError("C",
                            "symmetric part not positive definite (Theorem 1 needs C > 0; "
                            "set allow_undamped: true to permit it)");
    }
  } else {
    const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(C_sym, Eigen::EigenvaluesOnly);
    if (eig.eigenvalues().minCoeff() <
        -options.symmetry_tolerance * std::max(1.0, C_sym.cwiseAbs().maxCoeff())) {
      throw ValidationError("C", "symmetric part has a negative eigenvalue (energy source)");
    }
  }
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(s.W);
  const auto& sv = svd.singularValues();
  if (sv(m - 1) <= options.rank_tolerance * sv(0)) {
    throw ValidationError(
        "W", fmt::format("columns are linearly dependent (singular values {:.3g} .. {:.3g})", sv(0),
                         sv(m - 1)));
  }
  requireConditioned("M", "", s.M, options.max_condition);
  requireConditioned("K", "", s.K, options.max_condition);
  {
    const Eigen::MatrixXd G = s.W.transpose() * Eigen::LLT<Eigen::MatrixXd>(s.M).solve(s.W);
    requireConditioned("W", "the Delassus matrix G = W^T M^-1 W has ", 0.5 * (G + G.transpose()),
                       options.max_condition);
  }
  if (s.forcing.dimension() != f) {
    throw ValidationError("forcing",
                          fmt::format("has dimension {}, expected {}", s.forcing.dimension(), f));
  }
  if (s.gap_offset.dimension() != m) {
    throw ValidationError(
        "gap_offset", fmt::format("has dimension {}, expected {}", s.gap_offset.dimension(), m));
  }
  try {
    laws::validateImpactLaw(s.impact_law, static_cast<int>(m));
  } catch (const std::invalid_argument& e) {
    throw ValidationError("impact_law", e.what());
  }
  if (s.master) {
    requireState("master", *s.master, static_cast<int>(f));
    const Eigen::VectorXd g = s.W.transpose() * s.master->q0 + s.g_r + s.gap_offset.value(0.0);
    for (Eigen::Index i = 0; i < m; ++i) {
      if (g(i) < -options.initial_gap_tolerance) {
        throw ValidationError("master.q0",
                              fmt::format("violates contact {}: g = {:.6g} < 0 at t = 0", i, g(i)));
      }
    }
  }
  if (s.master)
    requireFiniteEnergy("master", s, s.master->q0, s.master->u0, "the energy", "q", "u");
  if (s.slave) {
    requireState("slave", *s.slave, static_cast<int>(f));
    requireFiniteEnergy("slave", s, s.slave->q0, s.slave->u0, "the energy", "q", "u");
  }
  if (s.master && s.slave) {
    // V(0) of eq. 47 on e = q_s - q_m, v = u_s - u_m (the observer's Lyapunov function) can
    // overflow although both energies are finite (it is at most twice their sum).
    requireFiniteEnergy("slave", s, s.slave->q0 - s.master->q0, s.slave->u0 - s.master->u0, "V0",
                        "e", "v");
  }
}

}  // namespace impactkit::core
