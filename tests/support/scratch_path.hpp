#pragma once
/// \file
/// \brief Fresh paths under the system's temporary directory for tests that write files: one
/// folder per test program and process (`impactkit_<suite>_<pid>`), so tests that ctest runs in
/// parallel never share one, and whatever an earlier run left there is removed first.

#include <unistd.h>

#include <filesystem>
#include <string>

namespace impactkit::test {

enum class Scratch { Absent, Created };

/// `<tmp>/impactkit_<suite>_<pid>/<name>`, removed (its parent folder exists); created empty
/// when `state` is Created (an output directory a command must make itself stays Absent).
inline std::filesystem::path scratchPath(const std::string& suite, const std::string& name,
                                         Scratch state = Scratch::Absent) {
  const auto p = std::filesystem::temp_directory_path() /
                 ("impactkit_" + suite + "_" + std::to_string(::getpid())) / name;
  std::filesystem::remove_all(p);
  std::filesystem::create_directories(p.parent_path());
  if (state == Scratch::Created) std::filesystem::create_directories(p);
  return p;
}

/// A fresh, empty directory `<tmp>/impactkit_<name>_<pid>`.
inline std::filesystem::path scratchDirectory(const std::string& name) {
  const auto dir = std::filesystem::temp_directory_path() /
                   ("impactkit_" + name + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

}  // namespace impactkit::test
