#pragma once
/// \file
/// \brief Writing result files atomically: a reader (or an interrupted run) sees either the old
/// file or the complete new one, never a torn one. And the output directory a run owns: every
/// file it may write is removed when it starts, so that no file in it belongs to another run.

#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "impactkit/core/io/io_error.hpp"

namespace impactkit::analysis {

/// Writes `content` to `<path>.tmp.<pid>`, flushes it, and renames it onto `path` (atomic on
/// POSIX file systems). Creates missing parent directories. Throws core::IoError naming the
/// path on any failure, after removing the temporary file.
void writeFileAtomically(const std::filesystem::path& path, std::string_view content);

/// Makes `dir` the output directory of a run: creates it (and its parents) if missing, and
/// removes each of `files` (names relative to `dir`; a name ending in '/' is a subdirectory,
/// removed with its content) that exists, so that none of them is left from an earlier run,
/// whatever happens later. Files not listed (the user's own) are kept. Throws core::IoError when
/// `dir` is empty, is not a directory, or cannot be created or cleared.
void prepareOutputDirectory(const std::filesystem::path& dir,
                            const std::vector<std::string>& files);

/// The files a figure called `name` may leave (name.gp, name.log, name.png, name.svg, and their
/// temporaries), for prepareOutputDirectory.
[[nodiscard]] std::vector<std::string> figureFiles(const std::string& name);

}  // namespace impactkit::analysis
