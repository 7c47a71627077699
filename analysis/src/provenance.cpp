#include "provenance.hpp"

#include <unistd.h>

#include <vector>

#include "impactkit/version.hpp"

namespace impactkit::analysis {

void addProvenance(nlohmann::json& run, const std::string& command_line) {
  run["command_line"] = command_line;
  char host[256] = {0};
  ::gethostname(host, sizeof(host) - 1);
  run["host"] = host;
  run["version"] = kVersion;
}

}  // namespace impactkit::analysis
