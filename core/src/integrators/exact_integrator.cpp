#include "impactkit/core/integrators/exact_integrator.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <unsupported/Eigen/MatrixFunctions>

#include "integrators/block_structure.hpp"

namespace impactkit::core {

namespace {
/// Taylor terms kept at most: |tau| rho(A) <= pi/4 needs about 15 for round-off; the cap only
/// matters for strongly non-normal generators, where the stop test below decides.
constexpr int kMaxTaylorTerms = 40;
constexpr double kEps = std::numeric_limits<double>::epsilon();

/// The exact nonzeros of a dense matrix, row-major.
Eigen::SparseMatrix<double, Eigen::RowMajor> nonzeros(const Eigen::MatrixXd& a) {
  std::vector<Eigen::Triplet<double>> entries;
  for (Eigen::Index j = 0; j < a.cols(); ++j) {
    for (Eigen::Index i = 0; i < a.rows(); ++i) {
      if (a(i, j) != 0.0) entries.emplace_back(static_cast<int>(i), static_cast<int>(j), a(i, j));
    }
  }
  Eigen::SparseMatrix<double, Eigen::RowMajor> s(a.rows(), a.cols());
  s.setFromTriplets(entries.begin(), entries.end());
  return s;
}
}  // namespace

LinearMode LinearMode::make(Eigen::MatrixXd A, double max_step) {
  if (A.rows() != A.cols() || A.rows() == 0) {
    throw std::invalid_argument("LinearMode: the generator must be square and non-empty");
  }
  if (!A.allFinite()) throw std::invalid_argument("LinearMode: non-finite generator");
  LinearMode mode;
  // Large generators: eigenvalues and e^{A h} block by block (integrators/block_structure.hpp,
  // exact: the blocks' closures are invariant); small ones as before, on all of A.
  const bool large = A.rows() >= kSparseMinSize;
  detail::BlockStructure blocks;
  double rho = 0.0;
  if (large) {
    blocks = detail::blockStructure(A);
    try {
      rho = detail::blockEigenvalues(A, blocks).cwiseAbs().maxCoeff();
    } catch (const std::runtime_error&) {
      throw std::runtime_error("LinearMode: eigenvalues of the generator did not converge");
    }
  } else {
    const Eigen::EigenSolver<Eigen::MatrixXd> eig(A, false);
    if (eig.info() != Eigen::Success) {
      throw std::runtime_error("LinearMode: eigenvalues of the generator did not converge");
    }
    rho = eig.eigenvalues().cwiseAbs().maxCoeff();
  }
  double h = rho > 0.0 ? std::numbers::pi / (4.0 * rho) : std::numeric_limits<double>::infinity();
  if (max_step > 0.0) h = std::min(h, max_step);
  if (!std::isfinite(h)) h = 1.0;  // nilpotent generator and no bound: any step is exact
  mode.sample_step = h;
  mode.transition = large ? detail::blockExp(A, h, blocks) : Eigen::MatrixXd((A * h).exp());
  const double size = static_cast<double>(A.rows()) * static_cast<double>(A.rows());
  if (A.rows() >= kSparseMinSize &&
      static_cast<double>((mode.transition.array() != 0.0).count()) <= kSparseMaxDensity * size &&
      static_cast<double>((A.array() != 0.0).count()) <= kSparseMaxDensity * size) {
    mode.sparse = true;
    mode.A_sparse = nonzeros(A);
    mode.transition_sparse = nonzeros(mode.transition);
  }
  mode.A = std::move(A);
  return mode;
}

ExactIntegrator::ExactIntegrator(int dimension, int roots) : n_(dimension), nroots_(roots) {
  if (dimension < 1) throw std::invalid_argument("ExactIntegrator: dimension must be >= 1");
  if (roots < 0) throw std::invalid_argument("ExactIntegrator: roots must be >= 0");
  dirs_.assign(static_cast<std::size_t>(roots), 0);
  roots_found_.assign(static_cast<std::size_t>(roots), 0);
}

void ExactIntegrator::setPhase(const LinearMode& mode, Eigen::MatrixXd root_rows) {
  const auto N = mode.A.rows();
  if (N < n_) throw std::invalid_argument("ExactIntegrator: generator smaller than the state");
  if (root_rows.rows() != nroots_ || root_rows.cols() != N) {
    throw std::invalid_argument("ExactIntegrator: root rows must be roots x N");
  }
  mode_ = &mode;
  R_ = std::move(root_rows);
  if (mode.sparse) {
    R_sparse_ = nonzeros(R_);
    RA_sparse_ = R_sparse_ * mode.A_sparse;
    RA_.resize(0, 0);
  } else {
    RA_ = R_ * mode.A;
  }
  if (taylor_.rows() != N) {
    taylor_.resize(N, kMaxTaylorTerms);
    z_prev_.setZero(N);
    z_n_.setZero(N);
    z_b_.setZero(N);
    work_.setZero(N);
  }
  root_poly_.resize(nroots_, kMaxTaylorTerms);
  rate_poly_.resize(nroots_, kMaxTaylorTerms);
  expanded_ = false;
}

void ExactIntegrator::reinit(double t0, const Eigen::Ref<const Eigen::VectorXd>& z0) {
  if (mode_ == nullptr) throw std::logic_error("ExactIntegrator::reinit before setPhase");
  if (z0.size() != mode_->A.rows()) {
    throw std::invalid_argument("ExactIntegrator::reinit: z0 must have N entries");
  }
  t_prev_ = t_n_ = t0;
  z_prev_ = z0;
  z_n_ = z0;
  rootRows(z_n_, r_a_, d_a_);
  expanded_ = false;
  has_stop_ = false;
  ++stats_.reinitialisations;
  ++stats_.root_evaluations;
}

void ExactIntegrator::setRootDirections(const std::vector<int>& directions) {
  if (static_cast<int>(directions.size()) != nroots_) {
    throw std::invalid_argument("ExactIntegrator::setRootDirections: wrong number of roots");
  }
  dirs_ = directions;
}

void ExactIntegrator::setStopTime(double t_stop) {
  if (!std::isfinite(t_stop)) throw std::invalid_argument("ExactIntegrator: non-finite stop time");
  has_stop_ = true;
  t_stop_ = t_stop;
}

void ExactIntegrator::rootRows(const Eigen::VectorXd& z, Eigen::VectorXd& r,
                               Eigen::VectorXd& d) const {
  if (mode_->sparse) {
    r.noalias() = R_sparse_ * z;
    d.noalias() = RA_sparse_ * z;
  } else {
    r.noalias() = R_ * z;
    d.noalias() = RA_ * z;
  }
}

void ExactIntegrator::expand(const Eigen::VectorXd& z_a) const {
  // K_0 = z_a, K_k = A K_{k-1} / k; stop once the term over the whole sample step is below
  // round-off of the largest term so far (the series of e^{A tau} z converges for every tau;
  // with |tau| rho(A) <= pi/4 the terms fall geometrically after the first few).
  const double h = mode_->sample_step;
  taylor_.col(0) = z_a;
  double largest = z_a.cwiseAbs().maxCoeff();
  double hk = 1.0;
  terms_ = 1;
  for (int k = 1; k < kMaxTaylorTerms; ++k) {
    if (mode_->sparse) {
      taylor_.col(k).noalias() = mode_->A_sparse * taylor_.col(k - 1);
    } else {
      taylor_.col(k).noalias() = mode_->A * taylor_.col(k - 1);
    }
    taylor_.col(k) /= static_cast<double>(k);
    hk *= h;
    terms_ = k + 1;
    const double size = taylor_.col(k).cwiseAbs().maxCoeff() * hk;
    largest = std::max(largest, size);
    if (k >= 3 && size <= 0.25 * kEps * largest) break;
  }
  if (mode_->sparse) {
    root_poly_.leftCols(terms_).noalias() = R_sparse_ * taylor_.leftCols(terms_);
    rate_poly_.leftCols(terms_).noalias() = RA_sparse_ * taylor_.leftCols(terms_);
  } else {
    root_poly_.leftCols(terms_).noalias() = R_ * taylor_.leftCols(terms_);
    rate_poly_.leftCols(terms_).noalias() = RA_ * taylor_.leftCols(terms_);
  }
  expanded_ = true;
}

void ExactIntegrator::flowAt(double tau, Eigen::VectorXd& z) const {
  z = taylor_.col(terms_ - 1);
  for (int k = terms_ - 2; k >= 0; --k) {
    z *= tau;
    z += taylor_.col(k);
  }
}

double ExactIntegrator::rootAt(int i, double tau) const {
  double v = root_poly_(i, terms_ - 1);
  for (int k = terms_ - 2; k >= 0; --k) v = v * tau + root_poly_(i, k);
  return v;
}

double ExactIntegrator::rootRateAt(int i, double tau) const {
  double v = rate_poly_(i, terms_ - 1);
  for (int k = terms_ - 2; k >= 0; --k) v = v * tau + rate_poly_(i, k);
  return v;
}

bool ExactIntegrator::crossed(int i, double before, double after) const {
  const int d = dirs_[static_cast<std::size_t>(i)];
  const bool down = before > 0.0 && after <= 0.0;
  const bool up = before < 0.0 && after >= 0.0;
  return d < 0 ? down : (d > 0 ? up : (down || up));
}

int ExactIntegrator::dip(int i, double r_a, double r_b, double d_a, double d_b) const {
  const int dir = dirs_[static_cast<std::size_t>(i)];
  if (dir <= 0 && r_a > 0.0 && r_b > 0.0 && d_a < 0.0 && d_b > 0.0) return -1;  // a minimum
  if (dir >= 0 && r_a < 0.0 && r_b < 0.0 && d_a > 0.0 && d_b < 0.0) return +1;  // a maximum
  return 0;
}

double ExactIntegrator::searchInterval(double tau_b, const Eigen::VectorXd& r_a,
                                       const Eigen::VectorXd& r_b, const Eigen::VectorXd& d_a,
                                       const Eigen::VectorXd& d_b) {
  const double t_tol = 4.0 * kEps * std::max(1.0, std::abs(t_a_) + tau_b);
  double best = -1.0;
  for (int i = 0; i < nroots_; ++i) {
    double hi = -1.0;
    if (crossed(i, r_a(i), r_b(i))) {
      hi = tau_b;
    } else {
      // A dip: the rate changes sign towards the forbidden side between the samples. Find the
      // extremum (bisection on the rate) and test the value there.
      const int kind = dip(i, r_a(i), r_b(i), d_a(i), d_b(i));
      if (kind == 0) continue;
      const bool min_dip = kind < 0;
      double lo = 0.0, up = tau_b;
      while (up - lo > t_tol) {
        const double mid = 0.5 * (lo + up);
        const double rate = rootRateAt(i, mid);
        ++stats_.root_evaluations;
        ((min_dip ? rate < 0.0 : rate > 0.0) ? lo : up) = mid;
      }
      if (crossed(i, r_a(i), rootAt(i, up))) hi = up;
    }
    if (hi < 0.0) continue;
    double lo = 0.0;
    while (hi - lo > t_tol) {
      const double mid = 0.5 * (lo + hi);
      ++stats_.root_evaluations;
      (crossed(i, r_a(i), rootAt(i, mid)) ? hi : lo) = mid;
    }
    if (best < 0.0 || hi < best) best = hi;
  }
  return best;
}

ExactIntegrator::Status ExactIntegrator::advance(double t_out, double& t,
                                                 Eigen::Ref<Eigen::VectorXd> y) {
  if (mode_ == nullptr) throw std::logic_error("ExactIntegrator::advance before setPhase");
  std::fill(roots_found_.begin(), roots_found_.end(), 0);
  const double h = mode_->sample_step;
  for (;;) {
    // As CVODE: an output before the stop time is returned first (interpolated), the stop time
    // only once t_out reaches it (then at t_stop exactly).
    const bool stop_reached = has_stop_ && t_stop_ <= t_n_;
    if (t_out <= t_n_ && !(stop_reached && t_stop_ <= t_out)) {
      t = t_out;  // already integrated past t_out (no root there): interpolate
      dky(t_out, 0, y);
      return Status::ReachedOutput;
    }
    if (stop_reached) {
      has_stop_ = false;
      t = t_n_;
      y = z_n_.head(n_);
      return Status::StopTime;
    }
    // The sample interval [t_n, b]: a full step with the cached transition (independent of the
    // output grid), or a partial one ending exactly at the stop time.
    const bool to_stop = has_stop_ && t_stop_ < t_n_ + h;
    const double b = to_stop ? t_stop_ : t_n_ + h;
    if (to_stop) {
      t_a_ = t_n_;
      expand(z_n_);
      flowAt(b - t_n_, z_b_);
    } else {
      if (mode_->sparse) {
        z_b_.noalias() = mode_->transition_sparse * z_n_;
      } else {
        z_b_.noalias() = mode_->transition * z_n_;
      }
      expanded_ = expanded_ && t_a_ == t_n_;
    }
    rootRows(z_b_, r_b_, d_b_);
    ++stats_.root_evaluations;
    bool suspect = false;
    for (int i = 0; i < nroots_ && !suspect; ++i) {
      // A sign change, or a dip towards zero that searchInterval would search: one of the
      // root's direction (a dip of an increasing-only root towards zero from above cannot end
      // in a root it reports; expanding for it was wasted work, the result is the same).
      suspect = crossed(i, r_a_(i), r_b_(i)) || dip(i, r_a_(i), r_b_(i), d_a_(i), d_b_(i)) != 0;
    }
    if (suspect) {
      if (!expanded_ || t_a_ != t_n_) {
        t_a_ = t_n_;
        expand(z_n_);
      }
      const double tau = searchInterval(b - t_n_, r_a_, r_b_, d_a_, d_b_);
      if (tau >= 0.0 && t_n_ + tau <= t_out) {
        for (int i = 0; i < nroots_; ++i) {
          const double after = rootAt(i, tau);
          if (crossed(i, r_a_(i), after)) {
            roots_found_[static_cast<std::size_t>(i)] = after > r_a_(i) ? 1 : -1;
          }
        }
        t_prev_ = t_n_;
        z_prev_ = z_n_;
        t_n_ = t_a_ + tau;
        flowAt(tau, z_n_);
        rootRows(z_n_, r_a_, d_a_);
        ++stats_.steps;
        t = t_n_;
        y = z_n_.head(n_);
        return Status::Root;
      }
      if (tau >= 0.0) {  // the root lies beyond t_out: report t_out, find the root next call
        t = t_out;
        flowAt(t_out - t_a_, work_);
        y = work_.head(n_);
        return Status::ReachedOutput;
      }
    }
    t_prev_ = t_n_;
    z_prev_ = z_n_;
    t_n_ = b;
    z_n_ = z_b_;
    r_a_ = r_b_;
    d_a_ = d_b_;
    ++stats_.steps;  // b = t_stop: the loop top returns t_out first if it comes before
  }
}

double ExactIntegrator::levelCrossing(int i, double level) const {
  if (mode_ == nullptr) throw std::logic_error("ExactIntegrator::levelCrossing before setPhase");
  if (i < 0 || i >= nroots_)
    throw std::invalid_argument("ExactIntegrator::levelCrossing: no such root");
  if (!expanded_ || t_a_ != t_prev_) {
    t_a_ = t_prev_;
    expand(z_prev_);
  }
  double lo = 0.0, hi = t_n_ - t_prev_;
  if (!(hi > 0.0) || !(rootAt(i, lo) - level > 0.0) || rootAt(i, hi) - level > 0.0)
    return std::numeric_limits<double>::quiet_NaN();
  const double t_tol = 2.0 * kEps * std::max(1.0, std::abs(t_n_));
  while (hi - lo > t_tol) {
    const double mid = 0.5 * (lo + hi);
    (rootAt(i, mid) - level > 0.0 ? lo : hi) = mid;
  }
  return t_prev_ + hi;
}

void ExactIntegrator::dky(double t, int k, Eigen::Ref<Eigen::VectorXd> out) const {
  if (mode_ == nullptr) throw std::logic_error("ExactIntegrator::dky before setPhase");
  if (k < 0 || k > 1) throw std::invalid_argument("ExactIntegrator::dky: k must be 0 or 1");
  // Expand at the start of the interval holding t (the last interval, else the current point).
  const bool last = t >= t_prev_ && t <= t_n_;
  const double base = last ? t_prev_ : t_n_;
  if (!expanded_ || t_a_ != base) {
    t_a_ = base;
    expand(last ? z_prev_ : z_n_);
  }
  flowAt(t - t_a_, dky_work_);
  if (k == 1) {
    if (mode_->sparse) {
      out = (mode_->A_sparse * dky_work_).head(n_);
    } else {
      out = (mode_->A * dky_work_).head(n_);
    }
  } else {
    out = dky_work_.head(n_);
  }
}

}  // namespace impactkit::core
