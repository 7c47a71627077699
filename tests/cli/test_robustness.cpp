#define BOOST_TEST_MODULE cli.robustness
#include <boost/test/unit_test.hpp>

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "cli_runner.hpp"
#include "scratch_path.hpp"
#include "text_file.hpp"

// impactkit robustness end to end (docs/robustness.md, "The noise-level study").

using impactkit::test::readText;
using impactkit::test::runCli;
namespace fs = std::filesystem;
using json = nlohmann::json;

namespace {
fs::path scratch(const std::string& name) {
  return impactkit::test::scratchPath("cli_robustness", name);
}
std::string q(const fs::path& p) {
  std::string s(1, '\'');
  s.append(p.string()).push_back('\'');
  return s;
}
const std::string kStudy = "robustness --example double-mass --t-end 40 --trials 2 --quiet";
}  // namespace

BOOST_AUTO_TEST_CASE(a_small_study_writes_its_files_and_resumes) {
  const auto dir = scratch("run");
  fs::remove_all(dir);
  const auto r = runCli(kStudy + " --jitter 0,1e-4,1e-3 --false-rate 0.05 --out " + q(dir));
  BOOST_TEST_REQUIRE(r.exit_code == 0, r.err);
  for (const char* f : {"study.json", "trials.jsonl", "summary.json", "report.md", "floor.png",
                        "floor.svg", "vt.png", "vt.svg"})
    BOOST_TEST(fs::exists(dir / f), f);
  const auto s = json::parse(readText(dir / "summary.json"));
  // 4 levels x 2 gates (the default none,window).
  BOOST_TEST(s["results"]["levels"].size() == 8u);
  BOOST_TEST(s["results"]["fits"].size() == 4u);
  const auto& l = s["results"]["levels"][0];
  BOOST_TEST(l["kind"] == "jitter");
  BOOST_TEST(l["gating"] == "none");
  BOOST_TEST(l["trials"] == 2);
  for (const char* k : {"V_floor", "fraction_reached", "median_t_reach", "worst_V_increase"})
    BOOST_TEST(l.contains(k), k);
  BOOST_TEST(s["run"]["complete"] == true);
  // Resume of a complete study: nothing to do, the same results.
  const auto again =
      runCli(kStudy + " --jitter 0,1e-4,1e-3 --false-rate 0.05 --resume --out " + q(dir));
  BOOST_TEST_REQUIRE(again.exit_code == 0, again.err);
  BOOST_TEST(json::parse(readText(dir / "summary.json"))["results"] == s["results"]);
  // A resume of another study is refused, naming the first differing field.
  const auto other = runCli(kStudy + " --jitter 0,1e-4 --false-rate 0.05 --resume --out " + q(dir));
  BOOST_TEST(other.exit_code == 2);
  BOOST_TEST(other.err.find("--resume") != std::string::npos, other.err);
  BOOST_TEST(other.err.find("noise is") != std::string::npos, other.err);
  // Without --resume an existing study is not overwritten.
  const auto clash = runCli(kStudy + " --jitter 0 --out " + q(dir));
  BOOST_TEST(clash.exit_code == 2);
  BOOST_TEST(clash.err.find("--resume") != std::string::npos, clash.err);
}

BOOST_AUTO_TEST_CASE(bad_input_names_the_flag) {
  const auto dir = scratch("bad");
  fs::remove_all(dir);
  struct Case {
    std::string args, flag;
  };
  for (const Case& c :
       {Case{"--jitter -1e-3", "--jitter"}, Case{"--miss 0,2", "--miss"},
        Case{"--swap 0.1 --gating maybe", "--gating"},
        Case{"--jitter 0 --gating-window 0", "--gating-window"},
        Case{"--jitter 0 --tail 2", "--tail"}, Case{"--jitter 0 --v-sync 0", "--v-sync"},
        Case{"--jitter 0 --trials 0", "--trials"}, Case{"", "--jitter"},
        Case{"--jitter 0 --slave-box 0:1", "--slave-box"}, Case{"--jitter x", "--jitter"}}) {
    const auto r = runCli(kStudy + " " + c.args + " --out " + q(dir));
    BOOST_TEST(r.exit_code == 2, c.args << ": " << r.err);
    BOOST_TEST(r.err.find(c.flag) != std::string::npos, c.args << ": " << r.err);
  }
}
