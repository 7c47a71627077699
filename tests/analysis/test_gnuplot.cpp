#define BOOST_TEST_MODULE analysis.gnuplot
#include <boost/test/unit_test.hpp>

#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "impactkit/analysis/gnuplot.hpp"
#include "scratch_path.hpp"
#include "text_file.hpp"

// gnuplotString against gnuplot itself: a script that prints the literal reproduces the text
// (control characters as spaces) and runs nothing; runGnuplot without a shell, in a directory
// whose name would be code to a shell; and its one-line errors.

namespace fs = std::filesystem;
using impactkit::analysis::GnuplotError;
using impactkit::analysis::gnuplotString;
using impactkit::analysis::runGnuplot;

namespace {

fs::path scratch(const std::string& name) {
  return impactkit::test::scratchPath("gnuplot", name, impactkit::test::Scratch::Created);
}

using impactkit::test::readText;

// Texts that would run commands if gnuplot evaluated them (each would create a file named
// MARK*), and gnuplot's enhanced-text and format characters.
const std::vector<std::string> kHostile = {
    "plain",
    "x\"; system(\"touch MARK1\"); print \"",
    "x'; system('touch MARK2'); print '",
    "`touch MARK3`",
    "$(touch MARK4) ${HOME}",
    "two\nlines\r\tand\x01 control",
    "back\\slash \\n \\\" \\'",
    "_x^2 {b} @ & ~ %% %s %d 100 %",
    "unicode: \xc3\xa9 \xc3\xbc \xe6\xbc\xa2 \xe2\x88\x9a",
    "''''",
    "'",
    "'a",
    "a'",
    "",
};

std::string withControlsAsSpaces(std::string s) {
  for (char& c : s) {
    const auto u = static_cast<unsigned char>(c);
    if (u < 0x20 || u == 0x7f) c = ' ';
  }
  return s;
}

bool anyMarker(const fs::path& dir) {
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    if (e.path().filename().string().rfind("MARK", 0) == 0) return true;
  }
  return false;
}

}  // namespace

BOOST_AUTO_TEST_CASE(literal_syntax) {
  BOOST_TEST(gnuplotString("abc") == "'abc'");
  BOOST_TEST(gnuplotString("it's") == "'it'.\"'\".'s'");
  BOOST_TEST(gnuplotString("a\nb\rc\td") == "'a b c d'");
  BOOST_TEST(gnuplotString("\"`$") == "'\"`$'");
  BOOST_TEST(gnuplotString("\xc3\xa9") == "'\xc3\xa9'");  // UTF-8 bytes kept
  BOOST_TEST(gnuplotString("") == "''");
}

BOOST_AUTO_TEST_CASE(round_trip_through_gnuplot_runs_nothing) {
  const auto dir = scratch("round_trip");
  std::string script = "set print 'printed.txt'\n";
  for (const auto& text : kHostile) script += "print " + gnuplotString(text) + "\n";
  // A title and a key entry with the same literals, rendered: still nothing runs.
  script += "set terminal pngcairo size 300,200\nset output 'p.png'\n";
  for (const auto& text : kHostile)
    script += "set title " + gnuplotString(text) + " noenhanced\nplot x title " +
              gnuplotString(text) + " noenhanced\n";
  script += "set output\n";
  const auto cwd_before = fs::current_path();
  BOOST_REQUIRE_NO_THROW(runGnuplot(dir, "print", script));
  std::string expected;
  for (const auto& text : kHostile) expected += withControlsAsSpaces(text) + "\n";
  BOOST_TEST(readText(dir / "printed.txt") == expected);
  BOOST_TEST(!anyMarker(dir));
  BOOST_TEST(!anyMarker(cwd_before));
  BOOST_TEST(fs::file_size(dir / "p.png") > 0u);
}

BOOST_AUTO_TEST_CASE(directory_name_is_never_parsed) {
  // A shell would run these; runGnuplot starts gnuplot without one.
  const auto dir = scratch("d'ir \"$(touch MARK5)\" `touch MARK6`; touch MARK7 \xc3\xa9");
  BOOST_REQUIRE_NO_THROW(runGnuplot(dir, "fig",
                                    "set terminal pngcairo size 200,100\nset output 'f.png'\n"
                                    "plot x notitle\nset output\n"));
  BOOST_TEST(fs::file_size(dir / "f.png") > 0u);
  BOOST_TEST(fs::exists(dir / "fig.gp"));
  BOOST_TEST(!anyMarker(dir.parent_path()));
  BOOST_TEST(!anyMarker(fs::current_path()));
}

BOOST_AUTO_TEST_CASE(gnuplot_error_is_one_line_with_its_message) {
  const auto dir = scratch("failing");
  try {
    runGnuplot(dir, "bad", "print 1\nplot no_such_variable_here\n");
    BOOST_FAIL("no GnuplotError");
  } catch (const GnuplotError& e) {
    const std::string what = e.what();
    BOOST_TEST(what.find('\n') == std::string::npos, what);
    BOOST_TEST(what.find((dir / "bad.gp").string()) != std::string::npos, what);
    BOOST_TEST(what.find((dir / "bad.log").string()) != std::string::npos, what);
    BOOST_TEST(what.find("exit status") != std::string::npos, what);
    // gnuplot's own line: "bad.gp" line 2: undefined variable: no_such_variable_here
    BOOST_TEST(what.find("undefined variable: no_such_variable_here") != std::string::npos, what);
  }
}

BOOST_AUTO_TEST_CASE(missing_gnuplot_is_one_line) {
  const auto dir = scratch("missing");
  const auto empty = scratch("empty_path");
  const std::string path = std::getenv("PATH") ? std::getenv("PATH") : "";
  ::setenv("PATH", empty.c_str(), 1);
  std::string what;
  try {
    runGnuplot(dir, "fig", "plot x\n");
  } catch (const GnuplotError& e) {
    what = e.what();
  }
  ::setenv("PATH", path.c_str(), 1);
  BOOST_TEST(what.find("cannot run gnuplot on " + (dir / "fig.gp").string()) != std::string::npos,
             what);
  BOOST_TEST(what.find('\n') == std::string::npos, what);
}
