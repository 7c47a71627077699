#include "impactkit/laws/impact_map.hpp"

#include <cmath>
#include <stdexcept>

namespace impactkit::laws {

DualImpactPoint dualPoint(const Eigen::Ref<const Eigen::VectorXd>& gamma_minus,
                          const ImpactOutcome& outcome) {
  return {0.5 * (gamma_minus + outcome.gamma_plus), outcome.Lambda};
}

double constraintKineticEnergy(const Eigen::LLT<Eigen::MatrixXd>& G_factor,
                               const Eigen::Ref<const Eigen::VectorXd>& gamma) {
  // 1/2 gamma^T G^-1 gamma = 1/2 |L^-1 gamma|^2 with G = L L^T.
  return 0.5 * G_factor.matrixL().solve(gamma).squaredNorm();
}

ConstraintVelocityMap::ConstraintVelocityMap(Eigen::MatrixXd G, ImpactLaw law, ContactSet closed,
                                             LcpOptions lcp)
    : G_(std::move(G)), law_(std::move(law)), closed_(std::move(closed)), lcp_(lcp) {
  if (G_.rows() != G_.cols()) throw std::invalid_argument("Delassus matrix is not square");
  G_llt_.compute(G_);
  if (G_llt_.info() != Eigen::Success) {
    throw std::invalid_argument("Delassus matrix is not positive definite");
  }
  validateImpactLaw(law_, static_cast<int>(G_.rows()));
  if (closed_.requiredContacts() > G_.rows()) {
    throw std::invalid_argument("closed set " + closed_.toString() + " names a missing contact");
  }
}

void ConstraintVelocityMap::apply(const Eigen::Ref<const Eigen::VectorXd>& gamma_minus,
                                  ImpactOutcome& out, ImpactWorkspace& ws) const {
  applyImpactLaw(law_, G_, gamma_minus, closed_, out, ws, lcp_);
}

Eigen::VectorXd ConstraintVelocityMap::operator()(
    const Eigen::Ref<const Eigen::VectorXd>& gamma_minus) const {
  ImpactOutcome out;
  ImpactWorkspace ws;
  apply(gamma_minus, out, ws);
  return out.gamma_plus;
}

double ConstraintVelocityMap::normGInverse(const Eigen::Ref<const Eigen::VectorXd>& x) const {
  return G_llt_.matrixL().solve(x).norm();
}

Eigen::MatrixXd delassusMatrix(const Eigen::Ref<const Eigen::MatrixXd>& M,
                               const Eigen::Ref<const Eigen::MatrixXd>& W) {
  const Eigen::LLT<Eigen::MatrixXd> llt(M);
  if (llt.info() != Eigen::Success) throw std::invalid_argument("M is not positive definite");
  return W.transpose() * llt.solve(W);
}

GeneralizedVelocityMap::GeneralizedVelocityMap(const Eigen::Ref<const Eigen::MatrixXd>& M,
                                               const Eigen::Ref<const Eigen::MatrixXd>& W,
                                               ImpactLaw law, ContactSet closed, LcpOptions lcp)
    : M_(M),
      W_(W),
      Minv_W_(Eigen::LLT<Eigen::MatrixXd>(M).solve(W)),
      S_(W.transpose() * Minv_W_, std::move(law), std::move(closed), lcp) {}

void GeneralizedVelocityMap::apply(const Eigen::Ref<const Eigen::VectorXd>& u_minus,
                                   Eigen::VectorXd& u_plus, ImpactOutcome& out,
                                   ImpactWorkspace& ws) const {
  const Eigen::VectorXd gamma_minus = W_.transpose() * u_minus;
  S_.apply(gamma_minus, out, ws);
  u_plus = u_minus + Minv_W_ * out.Lambda;
}

Eigen::VectorXd GeneralizedVelocityMap::operator()(
    const Eigen::Ref<const Eigen::VectorXd>& u_minus) const {
  Eigen::VectorXd u_plus;
  ImpactOutcome out;
  ImpactWorkspace ws;
  apply(u_minus, u_plus, out, ws);
  return u_plus;
}

double GeneralizedVelocityMap::normM(const Eigen::Ref<const Eigen::VectorXd>& v) const {
  return std::sqrt(v.dot(M_ * v));
}

}  // namespace impactkit::laws
