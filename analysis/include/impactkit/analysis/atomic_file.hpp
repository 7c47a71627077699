#pragma once
/// \file
/// \brief Writing result files atomically: a reader (or an interrupted run) sees either the old
/// file or the complete new one, never a torn one.

#include <filesystem>
#include <string_view>

namespace impactkit::analysis {

/// Writes `content` to `<path>.tmp.<pid>`, flushes it, and renames it onto `path` (atomic on
/// POSIX file systems). Creates missing parent directories. Throws std::runtime_error naming
/// the path on any failure, after removing the temporary file.
void writeFileAtomically(const std::filesystem::path& path, std::string_view content);

}  // namespace impactkit::analysis
