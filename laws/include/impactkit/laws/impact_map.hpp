#pragma once
/// \file
/// \brief The impact law seen in dual variables (eqs. 15-17) and as the velocity maps
/// S: gamma- -> gamma+ (eq. 19) and Z: u- -> u+ (eq. 20) of Proposition 1.

#include <Eigen/Cholesky>
#include <Eigen/Core>

#include "impactkit/laws/impact_law.hpp"

namespace impactkit::laws {

/// A point (gamma_bar, Lambda) of the graph of the impact map H, -Lambda in H(gamma_bar) (eq. 17).
struct DualImpactPoint {
  Eigen::VectorXd gamma_bar;  ///< mean constraint velocity (gamma+ + gamma-) / 2, eq. 16
  Eigen::VectorXd Lambda;     ///< impulse
};

/// The dual point of an impact outcome.
[[nodiscard]] DualImpactPoint dualPoint(const Eigen::Ref<const Eigen::VectorXd>& gamma_minus,
                                        const ImpactOutcome& outcome);

/// Constraint-space kinetic energy T = 1/2 gamma^T G^-1 gamma (the energy of the motion W^T u
/// sees; equals 1/2 |u|_M^2 when f = m), from a Cholesky factor of G.
[[nodiscard]] double constraintKineticEnergy(const Eigen::LLT<Eigen::MatrixXd>& G_factor,
                                             const Eigen::Ref<const Eigen::VectorXd>& gamma);

/// S: gamma- -> gamma+ for a fixed law and closed set (eq. 19). Holds G and its factor; calls
/// are const and thread-compatible when each thread passes its own workspace.
class ConstraintVelocityMap {
 public:
  ConstraintVelocityMap(Eigen::MatrixXd G, ImpactLaw law, ContactSet closed, LcpOptions lcp = {});

  /// gamma+ = S(gamma-).
  void apply(const Eigen::Ref<const Eigen::VectorXd>& gamma_minus, ImpactOutcome& out,
             ImpactWorkspace& ws) const;
  [[nodiscard]] Eigen::VectorXd operator()(
      const Eigen::Ref<const Eigen::VectorXd>& gamma_minus) const;

  /// |x|_{G^-1} = sqrt(x^T G^-1 x).
  [[nodiscard]] double normGInverse(const Eigen::Ref<const Eigen::VectorXd>& x) const;

  [[nodiscard]] const Eigen::MatrixXd& delassus() const { return G_; }
  [[nodiscard]] const Eigen::LLT<Eigen::MatrixXd>& delassusFactor() const { return G_llt_; }
  [[nodiscard]] const ImpactLaw& law() const { return law_; }
  [[nodiscard]] const ContactSet& closed() const { return closed_; }
  [[nodiscard]] int contacts() const { return static_cast<int>(G_.rows()); }

 private:
  Eigen::MatrixXd G_;
  Eigen::LLT<Eigen::MatrixXd> G_llt_;
  ImpactLaw law_;
  ContactSet closed_;
  LcpOptions lcp_;
};

/// Z: u- -> u+ = u- + M^-1 W Lambda(W^T u-) (eqs. 3, 20), from M and W. Factorizes M once.
class GeneralizedVelocityMap {
 public:
  GeneralizedVelocityMap(const Eigen::Ref<const Eigen::MatrixXd>& M,
                         const Eigen::Ref<const Eigen::MatrixXd>& W, ImpactLaw law,
                         ContactSet closed, LcpOptions lcp = {});

  [[nodiscard]] Eigen::VectorXd operator()(const Eigen::Ref<const Eigen::VectorXd>& u_minus) const;
  void apply(const Eigen::Ref<const Eigen::VectorXd>& u_minus, Eigen::VectorXd& u_plus,
             ImpactOutcome& out, ImpactWorkspace& ws) const;
  /// |v|_M = sqrt(v^T M v).
  [[nodiscard]] double normM(const Eigen::Ref<const Eigen::VectorXd>& v) const;
  [[nodiscard]] const ConstraintVelocityMap& constraintMap() const { return S_; }

 private:
  Eigen::MatrixXd M_;
  Eigen::MatrixXd W_;
  Eigen::MatrixXd Minv_W_;  // M^-1 W from the Cholesky factor of M (never an explicit inverse)
  ConstraintVelocityMap S_;
};

/// G = W^T M^-1 W (eq. 19), by a Cholesky solve with M.
[[nodiscard]] Eigen::MatrixXd delassusMatrix(const Eigen::Ref<const Eigen::MatrixXd>& M,
                                             const Eigen::Ref<const Eigen::MatrixXd>& W);

}  // namespace impactkit::laws
