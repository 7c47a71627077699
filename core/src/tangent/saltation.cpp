#include "impactkit/core/tangent/saltation.hpp"

#include <cmath>

#include "impactkit/laws/errors.hpp"

namespace impactkit::core {

Eigen::MatrixXd saltationMatrix(const Eigen::Ref<const Eigen::MatrixXd>& R_x,
                                const Eigen::Ref<const Eigen::VectorXd>& R_t,
                                const Eigen::Ref<const Eigen::VectorXd>& F_minus,
                                const Eigen::Ref<const Eigen::VectorXd>& F_plus,
                                const Eigen::Ref<const Eigen::RowVectorXd>& h_x, double hdot) {
  if (!(hdot != 0.0) || !std::isfinite(hdot))
    throw laws::NumericalError("saltation: the guard's rate is 0 (grazing): not differentiable");
  const Eigen::VectorXd jump = F_plus - R_x * F_minus - R_t;
  return R_x + jump * (h_x / hdot);
}

}  // namespace impactkit::core
