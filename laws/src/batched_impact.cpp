// BatchedImpact (batched_impact.hpp): the Newton and Poisson laws on a closed set of one or two
// contacts, the LCPs by their closed forms, one tight loop over the columns.

#include "impactkit/laws/batched_impact.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "impactkit/laws/lcp.hpp"

namespace impactkit::laws {

namespace {

// 0 <= z ⊥ G z + q >= 0 for SPD 2 x 2 G (unique solution): the first admissible active set.
struct Lcp2 {
  double g11, g12, g22, l11, l21, l22;
  inline void solve(double q1, double q2, double& z1, double& z2) const {
    if (q1 >= 0.0 && q2 >= 0.0) {
      z1 = z2 = 0.0;
      return;
    }
    const double a = -q1 / g11;  // {1}
    if (a >= 0.0 && q2 + g12 * a >= 0.0) {
      z1 = a;
      z2 = 0.0;
      return;
    }
    const double b = -q2 / g22;  // {2}
    if (b >= 0.0 && q1 + g12 * b >= 0.0) {
      z1 = 0.0;
      z2 = b;
      return;
    }
    // {1, 2}: G z = -q by the factor L L^T.
    const double y1 = -q1 / l11;
    const double y2 = (-q2 - l21 * y1) / l22;
    z2 = std::max(0.0, y2 / l22);
    z1 = std::max(0.0, (y1 - l21 * z2) / l11);
  }
};

}  // namespace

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
  l11_ = std::sqrt(g11_);
  if (k_ == 2) {
    l21_ = g12_ / l11_;
    const double d = g22_ - l21_ * l21_;
    if (!(d > 0.0)) throw LcpError("Delassus block G_JJ is not positive definite");
    l22_ = std::sqrt(d);
  }
}

void BatchedImpact::apply(const Eigen::Ref<const Eigen::MatrixXd>& gamma_J,
                          Eigen::Ref<Eigen::MatrixXd> Lambda_J,
                          Eigen::Ref<Eigen::MatrixXd> gamma_plus_J) const {
  const Eigen::Index N = gamma_J.cols();
  if (gamma_J.rows() != k_ || Lambda_J.rows() != k_ || gamma_plus_J.rows() != k_ ||
      Lambda_J.cols() != N || gamma_plus_J.cols() != N)
    throw std::invalid_argument("BatchedImpact::apply: blocks must be k x N");
  const bool poisson = kind_ == ImpactLawKind::Poisson;
  if (k_ == 1) {
    // Both laws: Lambda = (1 + e) max(0, -gamma / G_ii) (the Poisson expansion LCP has q >= 0).
    const double c = (1.0 + e1_) / g11_;
    for (Eigen::Index n = 0; n < N; ++n) {
      const double g = gamma_J(0, n);
      const double L = g < 0.0 ? -c * g : (std::isnan(g) ? g : 0.0);
      Lambda_J(0, n) = L;
      gamma_plus_J(0, n) = g + g11_ * L;
    }
    return;
  }
  const Lcp2 lcp{g11_, g12_, g22_, l11_, l21_, l22_};
  for (Eigen::Index n = 0; n < N; ++n) {
    const double q1 = gamma_J(0, n), q2 = gamma_J(1, n);
    double L1, L2;
    if (!std::isfinite(q1) || !std::isfinite(q2)) {
      L1 = L2 = std::numeric_limits<double>::quiet_NaN();
    } else if (poisson) {
      double c1, c2, z1, z2;
      lcp.solve(q1, q2, c1, c2);  // compression, eq. 13
      const double gc1 = q1 + g11_ * c1 + g12_ * c2, gc2 = q2 + g12_ * c1 + g22_ * c2;
      const double ec1 = e1_ * c1, ec2 = e2_ * c2;
      lcp.solve(gc1 + g11_ * ec1 + g12_ * ec2, gc2 + g12_ * ec1 + g22_ * ec2, z1, z2);  // eq. 14
      L1 = c1 + z1 + ec1;
      L2 = c2 + z2 + ec2;
    } else {
      lcp.solve((1.0 + e1_) * q1, (1.0 + e2_) * q2, L1, L2);  // eq. 12
    }
    Lambda_J(0, n) = L1;
    Lambda_J(1, n) = L2;
    gamma_plus_J(0, n) = q1 + g11_ * L1 + g12_ * L2;
    gamma_plus_J(1, n) = q2 + g12_ * L1 + g22_ * L2;
  }
}

}  // namespace impactkit::laws
