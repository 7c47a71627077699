#pragma once
/// \file
/// \brief What every summary.json of analysis says about its run (private to analysis): one copy
/// for the studies and the run directory. The JSON of a vector: impactkit/analysis/json_values.hpp.

#include <nlohmann/json.hpp>
#include <string>

#include "impactkit/analysis/json_values.hpp"

namespace impactkit::analysis {

/// Adds the run's provenance to a summary.json "run" block: command_line (as given), host
/// (gethostname) and version (impactkit's).
void addProvenance(nlohmann::json& run, const std::string& command_line);

}  // namespace impactkit::analysis
