#define BOOST_TEST_MODULE cli.exit_codes
#include <boost/test/unit_test.hpp>

#include <filesystem>
#include <fstream>
#include <string>

#include "cli/cli_runner.hpp"
#include "impactkit/version.hpp"
#include "scratch_path.hpp"

// The exit-code contract (docs/errors.md): 2 bad input, 3 numerical failure only, 4 an I/O or
// environment failure (an output directory that cannot be made, a stdout that cannot be
// written); and what --help, --version and `example` print.

using impactkit::test::lineCount;
using impactkit::test::runCli;
namespace fs = std::filesystem;

namespace {

fs::path scratch(const std::string& name) {
  return impactkit::test::scratchPath("exit", name);
}

const char* const kCommands[] = {
    "simulate --example double-mass --t-end 0.5 --no-figure --quiet --out ",
    "observe --example double-mass --t-end 0.5 --no-figure --quiet --out ",
    "montecarlo --example double-mass --trials 2 --t-end 0.5 --threads 1 --no-figure --quiet "
    "--out ",
    "certify --example double-mass --samples 10 --out ",
    "check --example double-mass --t-end 1 --samples 10 --only energy_identity --out ",
    "accuracy --example double-mass --t-end 0.5 --rtols 1e-6 --steps none --no-figure --quiet "
    "--out ",
};

}  // namespace

BOOST_AUTO_TEST_CASE(an_existing_file_as_out_is_an_io_failure_exit_4) {
  const fs::path file = scratch("file");
  std::ofstream(file) << "not a directory\n";
  for (const std::string c : kCommands) {
    const auto r = runCli(c + "'" + file.string() + "'");
    BOOST_TEST(r.exit_code == 4, c << ": exit " << r.exit_code << " " << r.err);
    BOOST_TEST(lineCount(r.err) == 1, c << ": " << r.err);
    BOOST_TEST(r.err.find("I/O error") != std::string::npos, c << ": " << r.err);
    BOOST_TEST(r.err.find(file.string()) != std::string::npos, c << ": " << r.err);
  }
  BOOST_TEST(fs::is_regular_file(file));  // untouched
  fs::remove(file);
}

BOOST_AUTO_TEST_CASE(an_uncreatable_out_is_exit_4_and_an_empty_one_exit_2) {
  for (const std::string c : kCommands) {
    const auto r = runCli(c + "/proc/impactkit_no_such_dir/out");
    BOOST_TEST(r.exit_code == 4, c << ": exit " << r.exit_code << " " << r.err);
    BOOST_TEST(lineCount(r.err) == 1, c << ": " << r.err);
    BOOST_TEST(r.err.find("/proc/impactkit_no_such_dir") != std::string::npos, c << r.err);
    const auto e = runCli(c + "''");
    BOOST_TEST(e.exit_code == 2, c << "'': exit " << e.exit_code << " " << e.err);
    BOOST_TEST(lineCount(e.err) == 1, c << ": " << e.err);
    BOOST_TEST(e.err.find("--out: empty path") != std::string::npos, c << ": " << e.err);
  }
}

BOOST_AUTO_TEST_CASE(a_stdout_that_cannot_be_written_is_exit_4) {
  // /dev/full accepts the open and fails every write with ENOSPC.
  for (const std::string c : {"example beam", "example",
                              "impact --example double-mass "
                              "--gamma-minus -1,-1",
                              "--help", "certify --help", "--version",
                              "check --example double-mass --t-end 1 --samples 10 --only "
                              "energy_identity --out /tmp/impactkit_exit_full_check"}) {
    const auto r = runCli(c + " >/dev/full");
    BOOST_TEST(r.exit_code == 4, c << ": exit " << r.exit_code << " " << r.err);
    BOOST_TEST(lineCount(r.err) == 1, c << ": " << r.err);
    BOOST_TEST(r.err.find("cannot write to stdout") != std::string::npos, c << ": " << r.err);
  }
  // The same commands with a writable stdout exit 0.
  BOOST_TEST(runCli("example beam >/dev/null").exit_code == 0);
  fs::remove_all("/tmp/impactkit_exit_full_check");
}

BOOST_AUTO_TEST_CASE(version_flags_print_the_version) {
  for (const std::string flag : {"--version", "-V"}) {
    const auto r = runCli(flag);
    BOOST_TEST(r.exit_code == 0, flag << ": " << r.err);
    BOOST_TEST(r.out == "impactkit " + std::string(impactkit::kVersion) + "\n", flag << r.out);
    BOOST_TEST(r.err.empty(), r.err);
  }
}

BOOST_AUTO_TEST_CASE(every_help_states_the_exit_codes) {
  for (const std::string c : {"", "impact", "certify", "simulate", "observe", "example",
                              "montecarlo", "check", "accuracy", "measure", "periodic"}) {
    const auto r = runCli(c + " --help");
    BOOST_TEST(r.exit_code == 0, c);
    BOOST_TEST(r.out.find("Exit codes: 0 ok, 1 a check failed, 2 bad input, 3 numerical "
                          "failure, 4 I/O or environment") != std::string::npos,
               c << ": " << r.out);
  }
  BOOST_TEST(runCli("certify --help").out.find("'NOT monotone' both exit 0") != std::string::npos);
  BOOST_TEST(runCli("check --help").out.find("not_applicable") != std::string::npos);
}

BOOST_AUTO_TEST_CASE(example_without_a_name_lists_the_examples) {
  const auto r = runCli("example");
  BOOST_TEST(r.exit_code == 0, r.err);
  BOOST_TEST(r.out == "double-mass\nbeam\nimpact-oscillator\n");
}

BOOST_AUTO_TEST_CASE(example_prints_every_variant_that_example_runs) {
  // The printed file must be the system --example beam --node 1 --beam-stop moving runs: the
  // same impact through the file and through --example (and another one than the default).
  const fs::path dir = scratch("variant");
  fs::create_directories(dir);
  const auto printed = runCli("example beam --node 1 --beam-stop moving");
  BOOST_TEST_REQUIRE(printed.exit_code == 0, printed.err);
  std::ofstream(dir / "beam1.yaml") << printed.out;
  const std::string impact = "impact --gamma-minus -1 ";
  const auto through_file = runCli(impact + "--system '" + (dir / "beam1.yaml").string() + "'");
  const auto through_example = runCli(impact + "--example beam --node 1 --beam-stop moving");
  const auto default_beam = runCli(impact + "--example beam");
  BOOST_TEST_REQUIRE(through_file.exit_code == 0, through_file.err);
  BOOST_TEST(through_file.out == through_example.out);
  BOOST_TEST(through_file.out != default_beam.out);
  const auto simulate = [&](const std::string& source, const std::string& out) {
    return runCli("simulate " + source + " --t-end 0.3 --no-figure --quiet --out '" +
                  (dir / out).string() + "'");
  };
  BOOST_TEST_REQUIRE(simulate("--system '" + (dir / "beam1.yaml").string() + "'", "a").exit_code ==
                     0);
  BOOST_TEST_REQUIRE(simulate("--example beam --node 1 --beam-stop moving", "b").exit_code == 0);
  auto text = [](const fs::path& p) {
    std::ifstream in(p);
    return std::string(std::istreambuf_iterator<char>(in), {});
  };
  BOOST_TEST(text(dir / "a" / "events.csv") == text(dir / "b" / "events.csv"));
  BOOST_TEST(text(dir / "a" / "trajectory.csv") == text(dir / "b" / "trajectory.csv"));
  const auto bad = runCli("example double-mass --node 1");
  BOOST_TEST(bad.exit_code == 2);
  BOOST_TEST(bad.err.find("--node") != std::string::npos, bad.err);
  fs::remove_all(dir);
}

BOOST_AUTO_TEST_CASE(commands_whose_result_is_files_print_nothing_on_stdout) {
  // One rule (README, "Output streams"): results that are values or verdicts on stdout; a
  // command whose result is files prints its progress and summary on stderr only.
  const fs::path dir = scratch("streams");
  for (const std::string c :
       {"simulate --example double-mass --t-end 0.5 --no-figure --out ",
        "montecarlo --example double-mass --trials 2 --t-end 0.5 --threads 1 --no-figure --out ",
        "accuracy --example double-mass --t-end 5 --rtols 1e-4,1e-6 --steps none --no-figure "
        "--out "}) {
    fs::remove_all(dir);
    const auto r = runCli(c + "'" + dir.string() + "'");
    BOOST_TEST(r.exit_code == 0, c << r.err);
    BOOST_TEST(r.out.empty(), c << ": stdout " << r.out);
    BOOST_TEST(!r.err.empty(), c);
  }
  fs::remove_all(dir);
}
