#pragma once
/// \file
/// \brief Eigen vectors and matrices as nlohmann::json values: one copy for every report and
/// summary the studies write (numbers as doubles, a matrix as an array of its rows).

#include <Eigen/Core>
#include <nlohmann/json.hpp>

namespace impactkit::analysis {

/// The components of v as a JSON array of numbers.
[[nodiscard]] nlohmann::json vectorJson(const Eigen::VectorXd& v);

/// The rows of A, each a JSON array of numbers.
[[nodiscard]] nlohmann::json matrixJson(const Eigen::MatrixXd& A);

}  // namespace impactkit::analysis
