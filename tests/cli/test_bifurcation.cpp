#define BOOST_TEST_MODULE cli.bifurcation
#include <boost/test/unit_test.hpp>

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "cli_runner.hpp"
#include "scratch_path.hpp"
#include "text_file.hpp"

using impactkit::test::readText;
using impactkit::test::runCli;
namespace fs = std::filesystem;

namespace {
fs::path scratch(const std::string& name) {
  return impactkit::test::scratchPath("cli_bifurcation", name);
}
std::string q(const fs::path& p) {
  std::string s(1, '\'');
  s.append(p.string()).push_back('\'');
  return s;
}
const std::string kSweep =
    "bifurcation --example impact-oscillator --parameter omega --from 2.5 --to 2.6 --values 11 "
    "--transient-periods 60 --sample-periods 8 --direction both --quiet ";
}  // namespace

BOOST_AUTO_TEST_CASE(sweep_end_to_end_with_figure_and_resume) {
  const auto dir = scratch("sweep");
  const auto r = runCli(kSweep + "--threads 2 --out " + q(dir));
  BOOST_TEST_REQUIRE(r.exit_code == 0, r.err);
  for (const char* f :
       {"samples.csv", "values.jsonl", "study.json", "summary.json", "diagram.png", "diagram.svg"})
    BOOST_TEST(fs::exists(dir / f), f);
  const auto s = nlohmann::json::parse(readText(dir / "summary.json"));
  BOOST_TEST(s["status"] == "complete");
  BOOST_TEST(s["values_done"] == 22);
  BOOST_TEST(s["values_failed"] == 0);
  BOOST_TEST(impactkit::test::lineCount(readText(dir / "samples.csv")) == 1 + 22 * 8);
  // A finished sweep resumed: nothing to run, the same files.
  const std::string samples = readText(dir / "samples.csv");
  const auto again = runCli(kSweep + "--threads 1 --resume --no-figure --out " + q(dir));
  BOOST_TEST_REQUIRE(again.exit_code == 0, again.err);
  BOOST_TEST(readText(dir / "samples.csv") == samples);
  // Without --resume an existing sweep is not overwritten; another sweep is refused on resume.
  const auto refused = runCli(kSweep + "--out " + q(dir));
  BOOST_TEST(refused.exit_code == 2);
  BOOST_TEST(refused.err.find("--resume") != std::string::npos, refused.err);
  const auto other = runCli(kSweep + "--blocks 2 --resume --out " + q(dir));
  BOOST_TEST(other.exit_code == 2);
  BOOST_TEST(other.err.find("blocks") != std::string::npos, other.err);
}

BOOST_AUTO_TEST_CASE(impact_section_and_bad_input) {
  const auto dir = scratch("impact");
  const auto r = runCli(
      "bifurcation --example impact-oscillator --parameter omega --from 2.4 --to 2.5 --values 3 "
      "--transient-periods 50 --sample-periods 4 --section impact[0] --coordinate phase --quiet "
      "--no-figure --out " +
      q(dir));
  BOOST_TEST_REQUIRE(r.exit_code == 0, r.err);
  const std::string text = readText(dir / "samples.csv");
  BOOST_TEST(text.rfind("direction,index,parameter,sample,t,phase,q0,u0,gamma\n", 0) == 0);
  auto bad = [](const std::string& args, const std::string& flag) {
    const auto e = runCli("bifurcation --example impact-oscillator --quiet --no-figure " + args);
    BOOST_TEST(e.exit_code == 2, args << ": " << e.err);
    BOOST_TEST(e.err.find(flag) != std::string::npos, args << ": " << e.err);
  };
  const std::string out = " --out " + q(scratch("bad"));
  bad("--parameter frequency --from 1 --to 2 --values 3" + out, "--parameter");
  bad("--parameter omega --from 1 --to 2 --values 3 --section impact[1]" + out, "--section");
  bad("--parameter omega --from 1 --to 2 --values 3 --coordinate q1" + out, "--coordinate");
  bad("--parameter omega --from 1 --to 2 --values 3 --direction sideways" + out, "--direction");
  bad("--parameter omega --from 1 --to 2 --values 3 --sample-periods 0" + out, "--sample-periods");
}
