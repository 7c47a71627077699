#pragma once
/// \file
/// \brief LinearLagrangianSystem: a validated system (eqs. 2-4, 24-28) with the quantities every
/// run needs computed once: the Cholesky factor of M, M^-1 W, the Delassus matrix
/// G = W^T M^-1 W (eq. 19) and its factor, and the energy norms.

#include <Eigen/Cholesky>
#include <Eigen/Core>

#include "impactkit/core/model/system_description.hpp"
#include "impactkit/core/model/validation.hpp"
#include "impactkit/laws/contact_set.hpp"

namespace impactkit::core {

class LinearLagrangianSystem {
 public:
  /// Validates (throws ValidationError naming the field) and factorizes.
  explicit LinearLagrangianSystem(SystemDescription description,
                                  const ValidationOptions& options = {});

  [[nodiscard]] const SystemDescription& description() const { return d_; }
  [[nodiscard]] const std::string& name() const { return d_.name; }
  [[nodiscard]] int dofs() const { return d_.dofs(); }
  [[nodiscard]] int contacts() const { return d_.contacts(); }
  [[nodiscard]] const Eigen::MatrixXd& M() const { return d_.M; }
  [[nodiscard]] const Eigen::MatrixXd& C() const { return d_.C; }
  [[nodiscard]] const Eigen::MatrixXd& K() const { return d_.K; }
  [[nodiscard]] const Eigen::MatrixXd& W() const { return d_.W; }
  [[nodiscard]] const Eigen::VectorXd& g_r() const { return d_.g_r; }
  [[nodiscard]] const HarmonicSignal& forcing() const { return d_.forcing; }
  [[nodiscard]] const HarmonicSignal& gapOffset() const { return d_.gap_offset; }
  [[nodiscard]] const laws::ImpactLaw& impactLaw() const { return d_.impact_law; }

  /// Cholesky factor of M (M = L L^T).
  [[nodiscard]] const Eigen::LLT<Eigen::MatrixXd>& massFactor() const { return M_llt_; }
  /// M^-1 W, f x m, from the factor of M.
  [[nodiscard]] const Eigen::MatrixXd& massInverseW() const { return Minv_W_; }
  /// G = W^T M^-1 W, eq. 19 (m x m, SPD since W has full column rank).
  [[nodiscard]] const Eigen::MatrixXd& delassus() const { return G_; }
  [[nodiscard]] const Eigen::LLT<Eigen::MatrixXd>& delassusFactor() const { return G_llt_; }
  /// G_JJ for a closed set J.
  [[nodiscard]] Eigen::MatrixXd delassusBlock(const laws::ContactSet& J) const;

  /// g = W^T q + g_r + r(t) (eq. 4 with the rheonomic offset).
  [[nodiscard]] Eigen::VectorXd gap(const Eigen::Ref<const Eigen::VectorXd>& q, double t) const;
  /// gamma = W^T u + r'(t).
  [[nodiscard]] Eigen::VectorXd constraintVelocity(const Eigen::Ref<const Eigen::VectorXd>& u,
                                                   double t) const;

  /// |u|_M = sqrt(u^T M u) and |q|_K = sqrt(q^T K q).
  [[nodiscard]] double normM(const Eigen::Ref<const Eigen::VectorXd>& u) const;
  [[nodiscard]] double normK(const Eigen::Ref<const Eigen::VectorXd>& q) const;
  /// 1/2 |du|_M^2 + 1/2 |dq|_K^2: the incremental energy V of eq. 30 / 47 for an error (dq, du).
  [[nodiscard]] double incrementalEnergy(const Eigen::Ref<const Eigen::VectorXd>& dq,
                                         const Eigen::Ref<const Eigen::VectorXd>& du) const;

 private:
  SystemDescription d_;
  Eigen::LLT<Eigen::MatrixXd> M_llt_;
  Eigen::MatrixXd Minv_W_;
  Eigen::MatrixXd G_;
  Eigen::LLT<Eigen::MatrixXd> G_llt_;
};

}  // namespace impactkit::core
