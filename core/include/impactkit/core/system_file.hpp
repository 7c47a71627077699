#pragma once
/// \file
/// \brief Reading system files (YAML; JSON is valid YAML). The schema is in docs/system-file.md.

#include <filesystem>
#include <stdexcept>
#include <string>

#include "impactkit/core/linear_lagrangian_system.hpp"
#include "impactkit/core/system_description.hpp"

namespace impactkit::core {

/// A malformed or invalid system file. what() is one line: "<source>:<line>: <field>: <problem>".
class SystemFileError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Parses system-file text; `source` names it in error messages. Checks the schema (known keys,
/// required keys, numeric entries, rectangular matrices) but not the mechanics (see validate()).
[[nodiscard]] SystemDescription parseSystemFile(const std::string& text, const std::string& source);

/// Reads and parses a file; throws SystemFileError if it is missing or unreadable.
[[nodiscard]] SystemDescription readSystemFile(const std::filesystem::path& path);

/// Writes a description as system-file YAML (every number in its shortest round-trip form, so that
/// parseSystemFile(formatSystemFile(d)) reproduces d exactly).
[[nodiscard]] std::string formatSystemFile(const SystemDescription& description);

/// Reads, parses and validates: a ready system. Validation errors become SystemFileError
/// "<path>: <field>: <problem>".
[[nodiscard]] LinearLagrangianSystem loadSystemFile(const std::filesystem::path& path);

}  // namespace impactkit::core
