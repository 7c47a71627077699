#include "impactkit/core/model/contact_forces.hpp"

#include <stdexcept>

namespace impactkit::core {

namespace {

Eigen::MatrixXd columns(const Eigen::MatrixXd& A, const laws::ContactSet& J) {
  Eigen::MatrixXd B(A.rows(), J.size());
  for (int k = 0; k < J.size(); ++k) B.col(k) = A.col(J[k]);
  return B;
}

Eigen::LLT<Eigen::MatrixXd> factorBlock(const LinearLagrangianSystem& s,
                                        const laws::ContactSet& J) {
  Eigen::LLT<Eigen::MatrixXd> llt(s.delassusBlock(J));
  if (llt.info() != Eigen::Success) {
    throw std::runtime_error("contact forces: Delassus block G_JJ of " + J.toString() +
                             " is not positive definite");
  }
  return llt;
}

}  // namespace

ContactForceDecision decideClosedContacts(const LinearLagrangianSystem& system,
                                          const laws::ContactSet& candidates,
                                          const Eigen::Ref<const Eigen::VectorXd>& a0, double t,
                                          double force_tolerance, const laws::LcpOptions& lcp) {
  const int m = system.contacts();
  ContactForceDecision out;
  out.lambda = Eigen::VectorXd::Zero(m);
  Eigen::VectorXd r2;
  system.gapOffset().secondDerivative(t, r2);
  out.gamma_dot = system.W().transpose() * a0 + r2;
  if (candidates.empty()) return out;
  const Eigen::MatrixXd G_JJ = system.delassusBlock(candidates);
  Eigen::VectorXd b(candidates.size());
  for (int k = 0; k < candidates.size(); ++k) b(k) = out.gamma_dot(candidates[k]);
  const laws::LcpSolution sol = laws::solveLcp(G_JJ, b, lcp);
  const double lambda_scale = b.cwiseAbs().maxCoeff() / G_JJ.diagonal().maxCoeff();
  std::vector<int> stuck;
  for (int k = 0; k < candidates.size(); ++k) {
    const int i = candidates[k];
    if (sol.z(k) > force_tolerance * lambda_scale && sol.z(k) > 0.0) {
      out.lambda(i) = sol.z(k);
      stuck.push_back(i);
    }
  }
  out.stuck = laws::ContactSet(stuck);
  out.gamma_dot += system.delassus() * out.lambda;
  return out;
}

Eigen::VectorXd projectPositions(const LinearLagrangianSystem& system, const laws::ContactSet& J,
                                 double t, Eigen::Ref<Eigen::VectorXd> q) {
  Eigen::VectorXd dq = Eigen::VectorXd::Zero(q.size());
  if (J.empty()) return dq;
  const Eigen::VectorXd g = system.gap(q, t);
  Eigen::VectorXd g_J(J.size());
  for (int k = 0; k < J.size(); ++k) g_J(k) = g(J[k]);
  const Eigen::VectorXd mu = factorBlock(system, J).solve(g_J);
  dq = -columns(system.massInverseW(), J) * mu;
  q += dq;
  return dq;
}

Eigen::VectorXd projectVelocities(const LinearLagrangianSystem& system, const laws::ContactSet& J,
                                  double t, Eigen::Ref<Eigen::VectorXd> u) {
  Eigen::VectorXd du = Eigen::VectorXd::Zero(u.size());
  if (J.empty()) return du;
  const Eigen::VectorXd gamma = system.constraintVelocity(u, t);
  Eigen::VectorXd gamma_J(J.size());
  for (int k = 0; k < J.size(); ++k) gamma_J(k) = gamma(J[k]);
  const Eigen::VectorXd mu = factorBlock(system, J).solve(gamma_J);
  du = -columns(system.massInverseW(), J) * mu;
  u += du;
  return du;
}

void StuckContactForces::reset(const LinearLagrangianSystem& system,
                               const laws::ContactSet& stuck) {
  system_ = &system;
  stuck_ = stuck;
  if (stuck.empty()) return;
  G_SS_ = factorBlock(system, stuck);
  W_S_ = columns(system.W(), stuck);
  MinvW_S_ = columns(system.massInverseW(), stuck);
  b_.resize(stuck.size());
  r2_.resize(system.contacts());
}

void StuckContactForces::apply(double t, Eigen::Ref<Eigen::VectorXd> a,
                               Eigen::Ref<Eigen::VectorXd> lambda) {
  lambda.setZero();
  if (stuck_.empty()) return;
  system_->gapOffset().secondDerivative(t, r2_);
  b_.noalias() = W_S_.transpose() * a;
  for (int k = 0; k < stuck_.size(); ++k) b_(k) += r2_(stuck_[k]);
  G_SS_.solveInPlace(b_);  // b <- G_SS^-1 b, so lambda_S = -b
  a.noalias() -= MinvW_S_ * b_;
  for (int k = 0; k < stuck_.size(); ++k) lambda(stuck_[k]) = -b_(k);
}

}  // namespace impactkit::core
