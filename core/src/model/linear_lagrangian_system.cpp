#include "impactkit/core/model/linear_lagrangian_system.hpp"

#include <cmath>

namespace impactkit::core {

LinearLagrangianSystem::LinearLagrangianSystem(SystemDescription description,
                                               const ValidationOptions& options)
    : d_(std::move(description)) {
  validate(d_, options);
  // Symmetrize what was accepted as symmetric up to round-off, so that factorizations see
  // exactly symmetric matrices.
  d_.M = 0.5 * (d_.M + d_.M.transpose()).eval();
  d_.K = 0.5 * (d_.K + d_.K.transpose()).eval();
  M_llt_.compute(d_.M);
  Minv_W_ = M_llt_.solve(d_.W);
  G_ = d_.W.transpose() * Minv_W_;
  G_ = 0.5 * (G_ + G_.transpose()).eval();
  G_llt_.compute(G_);
  if (G_llt_.info() != Eigen::Success) {
    throw ValidationError("W", "Delassus matrix W^T M^-1 W is not positive definite");
  }
}

Eigen::MatrixXd LinearLagrangianSystem::delassusBlock(const laws::ContactSet& J) const {
  Eigen::MatrixXd B(J.size(), J.size());
  for (int a = 0; a < J.size(); ++a) {
    for (int b = 0; b < J.size(); ++b) B(a, b) = G_(J[a], J[b]);
  }
  return B;
}

Eigen::VectorXd LinearLagrangianSystem::gap(const Eigen::Ref<const Eigen::VectorXd>& q,
                                            double t) const {
  Eigen::VectorXd g = d_.W.transpose() * q + d_.g_r;
  if (!d_.gap_offset.isZero()) g += d_.gap_offset.value(t);
  return g;
}

Eigen::VectorXd LinearLagrangianSystem::constraintVelocity(
    const Eigen::Ref<const Eigen::VectorXd>& u, double t) const {
  Eigen::VectorXd gamma = d_.W.transpose() * u;
  if (!d_.gap_offset.isZero()) gamma += d_.gap_offset.derivative(t);
  return gamma;
}

double LinearLagrangianSystem::normM(const Eigen::Ref<const Eigen::VectorXd>& u) const {
  return std::sqrt(u.dot(d_.M * u));
}

double LinearLagrangianSystem::normK(const Eigen::Ref<const Eigen::VectorXd>& q) const {
  return std::sqrt(q.dot(d_.K * q));
}

double LinearLagrangianSystem::incrementalEnergy(
    const Eigen::Ref<const Eigen::VectorXd>& dq,
    const Eigen::Ref<const Eigen::VectorXd>& du) const {
  // lazyProduct: coefficient-wise products, no heap temporary (V is evaluated at every sample).
  return 0.5 * du.dot(d_.M.lazyProduct(du)) + 0.5 * dq.dot(d_.K.lazyProduct(dq));
}

}  // namespace impactkit::core
