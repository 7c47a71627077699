#pragma once
/// \file
/// \brief The whole content of a file as a string (binary mode: bytes as written), for tests
/// that compare output files byte for byte (a missing file reads as ""), and its converse.

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace impactkit::test {

inline std::string readText(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

/// Writes `text` as the whole content of `path` (binary mode), e.g. a stale file of an earlier run.
inline void writeText(const std::filesystem::path& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << text;
}

}  // namespace impactkit::test
