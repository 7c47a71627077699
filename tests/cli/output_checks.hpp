#pragma once
// Checks on a simulate/observe output directory shared by the CLI robustness tests: the
// trajectory CSV made of whole lines, summary.json parsed with nlohmann_json.

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "scratch_path.hpp"
#include "text_file.hpp"

namespace impactkit::test {

/// Number of comma-separated fields of a line.
inline std::size_t fieldCount(const std::string& line) {
  std::size_t n = 1;
  for (char c : line) n += c == ',';
  return n;
}

/// Whether `text` is a CSV of whole lines: it ends with a newline and every line has the
/// header's number of fields. `lines` receives the number of lines (header included).
inline bool wholeCsv(const std::string& text, std::size_t& lines, std::string& problem) {
  lines = 0;
  if (text.empty() || text.back() != '\n') {
    problem = "does not end with a newline";
    return false;
  }
  std::istringstream in(text);
  std::string line;
  std::size_t columns = 0;
  while (std::getline(in, line)) {
    ++lines;
    const std::size_t n = fieldCount(line);
    if (lines == 1) columns = n;
    if (n != columns) {
      problem = "line " + std::to_string(lines) + " has " + std::to_string(n) +
                " fields, the header " + std::to_string(columns);
      return false;
    }
  }
  return true;
}

inline nlohmann::json readJson(const std::filesystem::path& path) {
  return nlohmann::json::parse(readText(path));
}

}  // namespace impactkit::test
