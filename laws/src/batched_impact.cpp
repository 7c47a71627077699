// BatchedImpact (batched_impact.hpp): the Newton and Poisson laws on a closed set of one or two
// contacts, the LCPs by their closed forms, one tight loop over the columns.

#include "impactkit/laws/batched_impact.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "impactkit/laws/lcp.hpp"

namespace impactkit::laws {

BatchedImpact::BatchedImpact(const ImpactLaw& law, const Eigen::Ref<const Eigen::MatrixXd>& G,
                             const ContactSet& closed)
    : kind_(law.kind), k_(closed.size()) {
  if (!supports(closed))
    throw std::invalid_argument("BatchedImpact: closed sets of 1 or 2 contacts only, not " +
                                closed.toString());
  if (G.rows() != G.cols() || law.restitution.size() != G.rows() ||
      closed.requiredContacts() > G.rows())
    throw std::invalid_argument("BatchedImpact: sizes of G, the law and the closed set disagree");
  const int i = closed[0];
  g11_ = G(i, i);
  e1_ = law.restitution(i);
  if (k_ == 2) {
    const int j = closed[1];
    g12_ = G(i, j);
    g22_ = G(j, j);
    e2_ = law.restitution(j);
  }
  if (!std::isfinite(g11_) || !std::isfinite(g12_) || !std::isfinite(g22_))
    throw LcpError("LCP data contain NaN or Inf (Delassus block G_JJ)");
  if (!(g11_ > 0.0)) throw LcpError("Delassus block G_JJ is not positive definite");
  c1_ = (1.0 + e1_) / g11_;
  inv_g11_ = 1.0 / g11_;
  l11_ = std::sqrt(g11_);
  inv_l11_ = 1.0 / l11_;
  if (k_ == 2) {
    l21_ = g12_ / l11_;
    const double d = g22_ - l21_ * l21_;
    if (!(d > 0.0)) throw LcpError("Delassus block G_JJ is not positive definite");
    l22_ = std::sqrt(d);
    inv_l22_ = 1.0 / l22_;
    inv_g22_ = 1.0 / g22_;
  }
}

void BatchedImpact::apply(const Eigen::Ref<const Eigen::MatrixXd>& gamma_J,
                          Eigen::Ref<Eigen::MatrixXd> Lambda_J,
                          Eigen::Ref<Eigen::MatrixXd> gamma_plus_J) const {
  const Eigen::Index N = gamma_J.cols();
  if (gamma_J.rows() != k_ || Lambda_J.rows() != k_ || gamma_plus_J.rows() != k_ ||
      Lambda_J.cols() != N || gamma_plus_J.cols() != N)
    throw std::invalid_argument("BatchedImpact::apply: blocks must be k x N");
  for (Eigen::Index n = 0; n < N; ++n) {
    const double g[2] = {gamma_J(0, n), k_ == 2 ? gamma_J(1, n) : 0.0};
    double L[2], gp[2];
    if (!std::isfinite(g[0]) || !std::isfinite(g[1])) {
      L[0] = L[1] = gp[0] = gp[1] = std::numeric_limits<double>::quiet_NaN();
    } else {
      column(g, L, gp);
    }
    for (int a = 0; a < k_; ++a) {
      Lambda_J(a, n) = L[a];
      gamma_plus_J(a, n) = gp[a];
    }
  }
}

}  // namespace impactkit::laws
