#include "impactkit/analysis/json_values.hpp"

#include <vector>

namespace impactkit::analysis {

nlohmann::json vectorJson(const Eigen::VectorXd& v) {
  return nlohmann::json(std::vector<double>(v.data(), v.data() + v.size()));
}

nlohmann::json matrixJson(const Eigen::MatrixXd& A) {
  nlohmann::json rows = nlohmann::json::array();
  for (Eigen::Index i = 0; i < A.rows(); ++i) rows.push_back(vectorJson(A.row(i).transpose()));
  return rows;
}

}  // namespace impactkit::analysis
