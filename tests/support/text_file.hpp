#pragma once
/// \file
/// \brief The whole content of a file as a string (binary mode: bytes as written), for tests
/// that compare output files byte for byte. A missing file reads as "".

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

}  // namespace impactkit::test
