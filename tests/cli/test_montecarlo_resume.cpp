#define BOOST_TEST_MODULE cli.montecarlo_resume
#include <boost/test/unit_test.hpp>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "cli/cli_runner.hpp"
#include "scratch_path.hpp"

// `montecarlo --resume` continues only the study its directory holds (study.json, the
// fingerprint: system content and every option that changes results), and the command line
// the reports print reruns the study exactly.

using impactkit::test::lineCount;
using impactkit::test::runCli;
using nlohmann::json;
namespace fs = std::filesystem;

namespace {

fs::path scratch(const std::string& name) {
  return impactkit::test::scratchPath("mcres", name);
}

std::string text(const fs::path& p) {
  std::ifstream in(p);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

json summary(const fs::path& dir) {
  return json::parse(text(dir / "summary.json"));
}

/// Splits a POSIX shell word list of plain words and single-quoted parts (the quoting the CLI
/// produces, with ' written as '\''), without a shell. Anything else fails the test.
std::vector<std::string> splitWords(const std::string& line) {
  std::vector<std::string> words;
  std::string word;
  bool in_word = false;
  for (std::size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (c == ' ') {
      if (in_word) words.push_back(word);
      word.clear();
      in_word = false;
    } else if (c == '\'') {
      const auto end = line.find('\'', i + 1);
      BOOST_TEST_REQUIRE(end != std::string::npos, "unterminated quote in " << line);
      word += line.substr(i + 1, end - i - 1);
      i = end;
      in_word = true;
    } else if (c == '\\' && i + 1 < line.size() && line[i + 1] == '\'') {
      word += '\'';
      ++i;
      in_word = true;
    } else {
      BOOST_TEST_REQUIRE(std::string("\"`$\\;&|<>()*?[]{}~!#\n\t").find(c) == std::string::npos,
                         "unquoted shell character '" << c << "' in " << line);
      word += c;
      in_word = true;
    }
  }
  if (in_word) words.push_back(word);
  return words;
}

/// Quotes one argument for runCli (which passes its text to /bin/sh), independently of the
/// CLI's own quoting.
std::string shellArg(const std::string& a) {
  std::string out = "'";
  for (char c : a) out += c == '\'' ? std::string("'\"'\"'") : std::string(1, c);
  return out + "'";
}

/// The study A of these tests, with `seed`, `t_end` and `threads` replaceable, into --out.
std::string study(const std::string& seed = "7", const std::string& t_end = "2",
                  const std::string& threads = "1") {
  return "montecarlo --example double-mass --trials 3 --seed " + seed + " --t-end " + t_end +
         " --threads " + threads + " --no-figure --quiet --out ";
}
const std::string kStudy = study();

}  // namespace

BOOST_AUTO_TEST_CASE(resume_refuses_another_study_naming_the_field) {
  const fs::path dir = scratch("a");
  const auto a = runCli(kStudy + "'" + dir.string() + "'");
  BOOST_TEST_REQUIRE(a.exit_code == 0, a.err);
  BOOST_TEST_REQUIRE(fs::exists(dir / "study.json"));
  const std::string trials_before = text(dir / "trials.jsonl");
  const std::string summary_before = text(dir / "summary.json");
  struct Case {
    std::string args, field, there, here;
  };
  const std::string other_system = std::string(IMPACTKIT_SOURCE_DIR) + "/docs/examples/beam.yaml";
  const std::vector<Case> cases = {
      {"", "seed", "7", "8"},
      {"", "t-end", "2.0", "3.0"},
      {"--sync-tol 1e-3", "sync-tol", "1e-06", "0.001"},
      {"--rtol 1e-8", "rtol", "1e-10", "1e-08"},
      {"--control newton-slave", "control", "\"none\"", "\"newton-slave\""},
  };
  for (const auto& c : cases) {
    const std::string base = c.field == "seed"    ? study("8")
                             : c.field == "t-end" ? study("7", "3")
                                                  : kStudy;
    const auto r = runCli(base + "'" + dir.string() + "' --resume " + c.args);
    BOOST_TEST(r.exit_code == 2, c.args << ": exit " << r.exit_code << " " << r.err);
    BOOST_TEST(lineCount(r.err) == 1, r.err);
    const std::string expected = c.field + " is " + c.there + " there, " + c.here + " here";
    BOOST_TEST(r.err.find(expected) != std::string::npos,
               c.args << ": expected '" << expected << "' in " << r.err);
  }
  // Another system (same options): the system's name, or its content, differs.
  {
    const std::string sys = "montecarlo --system '" + other_system +
                            "' --trials 3 --t-end 2 --seed 7 --threads 1 --no-figure --quiet "
                            "--out '" +
                            dir.string() + "' --resume";
    const auto r = runCli(sys);
    BOOST_TEST(r.exit_code == 2, r.err);
    BOOST_TEST(r.err.find("holds another study: system") != std::string::npos, r.err);
  }
  // Same system name, other content: a damping changed in a copy of the file.
  {
    const fs::path edited =
        dir.parent_path() / ("impactkit_mcres_dm_" + std::to_string(::getpid()) + ".yaml");
    std::string file = text(fs::path(IMPACTKIT_SOURCE_DIR) / "docs/examples/double-mass.yaml");
    const std::string damping = "C: [[0.04, -0.02], [-0.02, 0.02]]";
    const auto c = file.find(damping);
    BOOST_TEST_REQUIRE(c != std::string::npos);
    file.replace(c, damping.size(), "C: [[0.05, -0.02], [-0.02, 0.02]]");
    std::ofstream(edited) << file;
    const auto ok = runCli("impact --system '" + edited.string() + "' --gamma-minus -1,-1");
    BOOST_TEST_REQUIRE(ok.exit_code == 0, ok.err << file);
    const auto r = runCli("montecarlo --system '" + edited.string() +
                          "' --trials 3 --t-end 2 --seed 7 --threads 1 --no-figure --quiet "
                          "--out '" +
                          dir.string() + "' --resume");
    BOOST_TEST(r.exit_code == 2, r.err);
    BOOST_TEST(r.err.find("system-content-hash is") != std::string::npos, r.err);
    fs::remove(edited);
  }
  // Nothing of the study was touched by the refused runs.
  BOOST_TEST(text(dir / "trials.jsonl") == trials_before);
  BOOST_TEST(text(dir / "summary.json") == summary_before);
  // The same study resumes (nothing left to do) and reports the same results.
  const auto same = runCli(study("7", "2", "2") + "'" + dir.string() + "' --resume");
  BOOST_TEST(same.exit_code == 0, same.err);
  BOOST_TEST(text(dir / "trials.jsonl") == trials_before);
  BOOST_TEST(summary(dir)["results"] == json::parse(summary_before)["results"]);
  fs::remove_all(dir);
}

BOOST_AUTO_TEST_CASE(resume_refuses_trials_without_a_fingerprint) {
  const fs::path dir = scratch("nofp");
  fs::create_directories(dir);
  std::ofstream(dir / "trials.jsonl") << "";
  const auto r = runCli(kStudy + "'" + dir.string() + "' --resume");
  BOOST_TEST(r.exit_code == 2, r.err);
  BOOST_TEST(r.err.find("has no study.json") != std::string::npos, r.err);
  fs::remove_all(dir);
}

BOOST_AUTO_TEST_CASE(the_reported_command_line_reruns_the_study) {
  // A system file whose path needs quoting (a space and a quote), flags, a negative value.
  const fs::path base = scratch("cmd");
  const fs::path sysdir = base / "my systems";
  fs::create_directories(sysdir);
  const fs::path sys = sysdir / "it's double.yaml";
  fs::copy_file(fs::path(IMPACTKIT_SOURCE_DIR) / "docs/examples/double-mass.yaml", sys);
  const fs::path first = base / "first";
  const auto a = runCli("montecarlo --system " + shellArg(sys.string()) +
                        " --trials 3 --t-end 2 --seed 11 --threads 1 --slave-box "
                        "-0.5:0.5,-0.5:0.5,-0.2:0.2,-0.2:0.2 --no-figure --quiet --resume --out " +
                        shellArg(first.string()));
  BOOST_TEST_REQUIRE(a.exit_code == 0, a.err);
  const std::string line = summary(first)["run"]["command_line"];
  BOOST_TEST(line.find(" true") == std::string::npos, line);
  BOOST_TEST(line.find("--resume") == std::string::npos, line);
  auto words = splitWords(line);
  BOOST_TEST_REQUIRE(words.size() > 2u);
  BOOST_TEST(words[0] == "impactkit");
  BOOST_TEST((std::find(words.begin(), words.end(), sys.string()) != words.end()), line);
  BOOST_TEST((std::find(words.begin(), words.end(), "--quiet") != words.end()), line);
  // Rerun it into another directory: the same results.
  const fs::path second = base / "second";
  std::string args;
  for (std::size_t i = 1; i < words.size(); ++i) {
    if (words[i] == "--out" && i + 1 < words.size()) {
      args += " --out " + shellArg(second.string());
      ++i;
      continue;
    }
    args += " " + shellArg(words[i]);
  }
  const auto b = runCli(args);
  BOOST_TEST_REQUIRE(b.exit_code == 0, args << ": " << b.err);
  BOOST_TEST(summary(second)["results"] == summary(first)["results"]);
  BOOST_TEST(text(first / "report.md").find("Command: `" + line + "`") != std::string::npos);
  fs::remove_all(base);
}
