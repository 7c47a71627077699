#pragma once
/// \file
/// \brief Reading system files (YAML; JSON is valid YAML). The schema is in docs/system-file.md.

#include <cstdint>
#include <filesystem>
#include <stdexcept>
#include <string>

#include "impactkit/core/model/linear_lagrangian_system.hpp"
#include "impactkit/core/model/system_description.hpp"
#include "impactkit/laws/errors.hpp"

namespace impactkit::core {

/// A malformed or invalid system file. what() is one line: "<source>:<line>: <field>: <problem>"
/// (an InputError without field(): the file and line lead the message).
class SystemFileError : public laws::InputError {
 public:
  using laws::InputError::InputError;
};

/// Parses system-file text; `source` names it in error messages. Checks the schema (known keys,
/// required keys, numeric entries, rectangular matrices) but not the mechanics (see validate()).
[[nodiscard]] SystemDescription parseSystemFile(const std::string& text, const std::string& source);

/// The largest system file read (32 MiB): an f = 500 system (the limit of ValidationOptions) with
/// dense full-precision matrices is about 15 MB; a larger file, a device (/dev/zero) or a FIFO is
/// refused before parsing (yaml-cpp keeps the whole document in memory, about 100 bytes per entry).
inline constexpr std::uintmax_t kMaxSystemFileBytes = std::uintmax_t{32} << 20;

/// Reads a whole regular file of at most max_bytes bytes; throws std::runtime_error "<path>: ..."
/// for a missing file, a directory, a non-regular file (device, FIFO, socket) or a larger file
/// (`what` names the kind of file, `limit_name` the limit in the message).
[[nodiscard]] std::string readBoundedFile(const std::filesystem::path& path,
                                          std::uintmax_t max_bytes, const std::string& what,
                                          const std::string& limit_name);

/// Reads and parses a file; throws SystemFileError if it is missing, unreadable, not a regular
/// file or larger than max_bytes (`limit_name` names the limit in that message, e.g. the option
/// that sets it).
[[nodiscard]] SystemDescription readSystemFile(
    const std::filesystem::path& path, std::uintmax_t max_bytes = kMaxSystemFileBytes,
    const std::string& limit_name = "kMaxSystemFileBytes");

/// Writes a description as system-file YAML (every number in its shortest round-trip form, so that
/// parseSystemFile(formatSystemFile(d)) reproduces d exactly).
[[nodiscard]] std::string formatSystemFile(const SystemDescription& description);

/// Reads, parses and validates: a ready system. Validation errors become SystemFileError
/// "<path>: <field>: <problem>".
[[nodiscard]] LinearLagrangianSystem loadSystemFile(const std::filesystem::path& path);

}  // namespace impactkit::core
