#include "impactkit/core/integrators/mode_flow.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <cmath>
#include <stdexcept>
#include <unsupported/Eigen/MatrixFunctions>

#include "integrators/block_structure.hpp"

namespace impactkit::core {

ModeFlow::ModeFlow(const LinearLagrangianSystem& system, laws::ContactSet stuck)
    : stuck_(std::move(stuck)), f_(system.dofs()), m_(system.contacts()) {
  if (stuck_.requiredContacts() > m_) {
    throw std::invalid_argument("mode: stuck set " + stuck_.toString() +
                                " names a missing contact");
  }
  const auto& forcing = system.forcing().terms();
  const auto& offset = system.gapOffset().terms();
  for (const auto& h : forcing) terms_.push_back({h.omega, h.phase});
  for (const auto& h : offset) terms_.push_back({h.omega, h.phase});
  const int K = static_cast<int>(terms_.size());
  const int n = 2 * f_ + 1 + 2 * K;
  const int one = 2 * f_;  // index of the constant state
  auto cIndex = [&](int k) { return one + 1 + 2 * k; };

  // Constraint-force map on the stuck set: lambda_J = Y (K q + C u - f) - G_JJ^-1 r_J'',
  // Y = G_JJ^-1 W_J^T M^-1.
  const int k_stuck = stuck_.size();
  const Eigen::MatrixXd& MinvW = system.massInverseW();
  Eigen::MatrixXd MinvW_J(f_, k_stuck), W_J(f_, k_stuck);
  for (int a = 0; a < k_stuck; ++a) {
    MinvW_J.col(a) = MinvW.col(stuck_[a]);
    W_J.col(a) = system.W().col(stuck_[a]);
  }
  const Eigen::LLT<Eigen::MatrixXd> G_JJ(system.delassusBlock(stuck_));
  if (k_stuck > 0 && G_JJ.info() != Eigen::Success) {
    throw std::runtime_error("mode: Delassus block of " + stuck_.toString() +
                             " not positive definite");
  }
  const Eigen::MatrixXd Y =
      k_stuck ? Eigen::MatrixXd(G_JJ.solve(MinvW_J.transpose())) : Eigen::MatrixXd(0, f_);

  // force_rows_: lambda_J as a functional of z.
  force_rows_.setZero(k_stuck, n);
  if (k_stuck > 0) {
    force_rows_.leftCols(f_) = Y * system.K();
    force_rows_.middleCols(f_, f_) = Y * system.C();
    for (std::size_t k = 0; k < forcing.size(); ++k) {
      force_rows_.col(cIndex(static_cast<int>(k))) -= Y * forcing[k].amplitude;
    }
    const Eigen::MatrixXd Ginv = G_JJ.solve(Eigen::MatrixXd::Identity(k_stuck, k_stuck));
    for (std::size_t k = 0; k < offset.size(); ++k) {
      // r'' = -omega^2 a c_k on the stuck rows.
      Eigen::VectorXd a_J(k_stuck);
      for (int a = 0; a < k_stuck; ++a) a_J(a) = offset[k].amplitude(stuck_[a]);
      const double w = offset[k].omega;
      force_rows_.col(cIndex(static_cast<int>(forcing.size() + k))) += Ginv * (w * w * a_J);
    }
  }

  // Generator: q' = u; M u' = f - K q - C u + W_J lambda_J.
  A_.setZero(n, n);
  A_.block(0, f_, f_, f_).setIdentity();
  Eigen::MatrixXd acc = Eigen::MatrixXd::Zero(f_, n);  // M u' as a functional of z
  acc.leftCols(f_) = -system.K();
  acc.middleCols(f_, f_) = -system.C();
  for (std::size_t k = 0; k < forcing.size(); ++k)
    acc.col(cIndex(static_cast<int>(k))) += forcing[k].amplitude;
  if (k_stuck > 0) acc += W_J * force_rows_;
  A_.middleRows(f_, f_) = system.massFactor().solve(acc);
  for (int k = 0; k < K; ++k) {
    const double w = terms_[static_cast<std::size_t>(k)].omega;
    A_(cIndex(k), cIndex(k) + 1) = -w;  // c' = -omega s
    A_(cIndex(k) + 1, cIndex(k)) = w;   // s' = omega c
  }

  // Observables: g = W^T q + g_r + sum a c_k, gamma = W^T u - sum omega a s_k.
  gap_rows_.setZero(m_, n);
  velocity_rows_.setZero(m_, n);
  gap_rows_.leftCols(f_) = system.W().transpose();
  gap_rows_.col(one) = system.g_r();
  velocity_rows_.middleCols(f_, f_) = system.W().transpose();
  for (std::size_t k = 0; k < offset.size(); ++k) {
    const int c = cIndex(static_cast<int>(forcing.size() + k));
    gap_rows_.col(c) += offset[k].amplitude;
    velocity_rows_.col(c + 1) -= offset[k].omega * offset[k].amplitude;
  }

  if (n >= kBlockMinSize) {
    // Large generators block by block (integrators/block_structure.hpp): the same eigenvalues
    // and exponentials, each on the smallest closed subsystem (one 2 x 2 block per free mode of
    // a modal model) instead of all of A.
    blocks_ = std::make_shared<const detail::BlockStructure>(detail::blockStructure(A_));
    max_frequency_ = detail::blockEigenvalues(A_, *blocks_).imag().cwiseAbs().maxCoeff();
  } else {
    const Eigen::EigenSolver<Eigen::MatrixXd> eig(A_, false);
    max_frequency_ = eig.eigenvalues().imag().cwiseAbs().maxCoeff();
  }
}

Eigen::MatrixXd ModeFlow::transition(double dt) const {
  if (blocks_) return detail::blockExp(A_, dt, *blocks_);
  return (A_ * dt).exp();
}

Eigen::VectorXd ModeFlow::augment(const Eigen::Ref<const Eigen::VectorXd>& q,
                                  const Eigen::Ref<const Eigen::VectorXd>& u, double t) const {
  Eigen::VectorXd z(A_.rows());
  z.head(f_) = q;
  z.segment(f_, f_) = u;
  z(2 * f_) = 1.0;
  for (std::size_t k = 0; k < terms_.size(); ++k) {
    const double theta = terms_[k].omega * t + terms_[k].phase;
    z(2 * f_ + 1 + 2 * static_cast<int>(k)) = std::cos(theta);
    z(2 * f_ + 2 + 2 * static_cast<int>(k)) = std::sin(theta);
  }
  return z;
}

void ModeFlow::propagate(double t, double dt, Eigen::VectorXd& q, Eigen::VectorXd& u) const {
  const Eigen::VectorXd z = transition(dt) * augment(q, u, t);
  q = z.head(f_);
  u = z.segment(f_, f_);
}

}  // namespace impactkit::core
