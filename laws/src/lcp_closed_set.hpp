#pragma once
/// \file
/// \brief Private to laws: the LCP (G_JJ, q_J) of a closed set J of any size for the general
/// kernel (lcp.cpp: solveLcpRaw). G_JJ is gathered into a stack copy for |J| <= kSmallLcpCapacity
/// (into `heap_block` otherwise) and checked once; the raw kernel is called directly: no Eigen
/// temporaries, no allocation, for the small closed sets of every impact in a simulation.

#include <Eigen/Core>
#include <array>
#include <cmath>

#include "impactkit/laws/contact_set.hpp"
#include "lcp_kernel.hpp"

namespace impactkit::laws::detail {

class ClosedSetLcp {
 public:
  ClosedSetLcp(const Eigen::Ref<const Eigen::MatrixXd>& G, const ContactSet& J,
               Eigen::MatrixXd& heap_block, const LcpOptions& options)
      : k_(J.size()), options_(options), method_(resolveMethod(k_, options)) {
    if (k_ <= kSmallLcpCapacity) {
      block_ = small_.data();
    } else {
      heap_block.resize(k_, k_);
      block_ = heap_block.data();
    }
    bool finite = true;
    for (int b = 0; b < k_; ++b) {
      for (int a = 0; a < k_; ++a) {
        const double v = G(J[a], J[b]);
        finite = finite && std::isfinite(v);
        block_[a + b * k_] = v;
      }
    }
    if (!finite) throw LcpError("LCP data contain NaN or Inf (Delassus block G_JJ)");
  }

  /// z = solution of 0 <= z ⊥ G_JJ z + q >= 0; w = G_JJ z + q. Returns the relative residual.
  double solve(const double* q, double* z, double* w) const {
    for (int a = 0; a < k_; ++a) {
      if (!std::isfinite(q[a])) throw LcpError("LCP data contain NaN or Inf (velocity vector)");
    }
    int candidates = 0;
    return solveLcpRaw(k_, block_, k_, q, z, w, options_, method_, candidates);
  }

  /// (G_JJ)_ab.
  [[nodiscard]] double operator()(int a, int b) const { return block_[a + b * k_]; }

 private:
  int k_;
  const LcpOptions& options_;
  LcpMethod method_;
  std::array<double, kSmallLcpCapacity * kSmallLcpCapacity> small_;
  double* block_ = nullptr;
};

}  // namespace impactkit::laws::detail
