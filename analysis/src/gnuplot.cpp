#include "impactkit/analysis/gnuplot.hpp"

#include <cstdlib>
#include <stdexcept>

#include "impactkit/analysis/atomic_file.hpp"

namespace impactkit::analysis {

void runGnuplot(const std::filesystem::path& dir, const std::string& name,
                const std::string& script) {
  writeFileAtomically(dir / (name + ".gp"), script);
  std::string quoted = "'";
  for (char c : dir.string()) quoted += c == '\'' ? std::string("'\\''") : std::string(1, c);
  quoted += "'";
  const std::string cmd = "cd " + quoted + " && gnuplot " + name + ".gp > " + name + ".log 2>&1";
  const int status = std::system(cmd.c_str());
  if (status != 0) {
    throw std::runtime_error("gnuplot failed on " + (dir / (name + ".gp")).string() + " (status " +
                             std::to_string(status) + "), see " + (dir / (name + ".log")).string());
  }
}

}  // namespace impactkit::analysis
