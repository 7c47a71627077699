#pragma once
/// \file
/// \brief Rendering pictures with gnuplot: a script written next to its outputs, run in that
/// directory, so that a reader can edit and re-run it by hand.

#include <filesystem>
#include <string>

namespace impactkit::analysis {

/// Writes `script` to dir/<name>.gp and runs `gnuplot <name>.gp` in dir, its messages going to
/// dir/<name>.log. Throws std::runtime_error (naming the script and the log) if gnuplot is
/// missing or fails.
void runGnuplot(const std::filesystem::path& dir, const std::string& name,
                const std::string& script);

}  // namespace impactkit::analysis
