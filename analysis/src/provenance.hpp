#pragma once
/// \file
/// \brief What every summary.json of analysis says about its run, and the JSON of a vector
/// (private to analysis): one copy each for the studies and the run directory.

#include <Eigen/Core>
#include <nlohmann/json.hpp>
#include <string>

namespace impactkit::analysis {

/// The components of v as a JSON array of numbers.
[[nodiscard]] nlohmann::json vectorJson(const Eigen::VectorXd& v);

/// Adds the run's provenance to a summary.json "run" block: command_line (as given), host
/// (gethostname) and version (impactkit's).
void addProvenance(nlohmann::json& run, const std::string& command_line);

}  // namespace impactkit::analysis
