#define BOOST_TEST_MODULE cli.errors
#include <boost/test/unit_test.hpp>

#include <filesystem>
#include <fstream>
#include <regex>
#include <string>
#include <vector>

#include "cli/cli_runner.hpp"

// Runs every row of the table in docs/errors.md: the command from the repository root, its exit
// code, and one line on stderr containing the documented text.

namespace {

struct Row {
  std::string name, command, fragment;
  int exit_code = 0;
};

std::vector<Row> readTable() {
  std::ifstream in(std::filesystem::path(IMPACTKIT_SOURCE_DIR) / "docs" / "errors.md");
  BOOST_TEST_REQUIRE(in.good(), "docs/errors.md must exist");
  // | case | `impactkit ...` | exit | `fragment` |
  const std::regex row(
      R"(^\|\s*([^|]+?)\s*\|\s*`impactkit([^`]*)`\s*\|\s*(\d+)\s*\|\s*`([^`]+)`\s*\|\s*$)");
  std::vector<Row> rows;
  std::string line;
  while (std::getline(in, line)) {
    std::smatch m;
    if (std::regex_match(line, m, row)) rows.push_back({m[1], m[2], m[4], std::stoi(m[3])});
  }
  return rows;
}

}  // namespace

BOOST_AUTO_TEST_CASE(every_documented_error) {
  const auto rows = readTable();
  BOOST_TEST_REQUIRE(rows.size() >= 20u, "the table parsed: " << rows.size() << " rows");
  for (const auto& r : rows) {
    const auto result = impactkit::test::runCli(r.command + " ", IMPACTKIT_SOURCE_DIR);
    BOOST_TEST(result.exit_code == r.exit_code, r.name << ": exit " << result.exit_code);
    BOOST_TEST(impactkit::test::lineCount(result.err) == 1, r.name << ": stderr\n" << result.err);
    BOOST_TEST(result.err.find(r.fragment) != std::string::npos,
               r.name << ": stderr " << result.err);
  }
}
