// `impactkit lyapunov` end to end: the run directory (summary.json, running.csv, the figure), an
// interrupted run resumed to the same summary, and bad input naming its flag (exit 2).

#define BOOST_TEST_MODULE cli.lyapunov
#include <boost/test/unit_test.hpp>

#include <sys/wait.h>

#include <signal.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "cli/cli_runner.hpp"
#include "scratch_path.hpp"

namespace fs = std::filesystem;
using impactkit::test::runCli;
using impactkit::test::startCli;
using impactkit::test::waitExit;
using nlohmann::json;

namespace {

std::string text(const fs::path& p) {
  std::ifstream in(p);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

// Runs `args --out ref` to the end, then `args --out out` interrupted by SIGINT once
// `interrupt_now(checkpoint)` holds for its checkpoint.json (exit 130, the checkpoint kept, no
// summary), then `--resume`; returns the two summaries (reference, resumed).
template <class Ready>
std::pair<json, json> interruptAndResume(const std::string& name,
                                         const std::vector<std::string>& args,
                                         Ready interrupt_now) {
  const auto ref = impactkit::test::scratchPath("cli_lyapunov", name + "-reference");
  const auto out = impactkit::test::scratchPath("cli_lyapunov", name + "-interrupted");
  std::string common;
  for (const auto& a : args) common += a + " ";
  const auto full = runCli(common + "--out '" + ref.string() + "'");
  BOOST_TEST_REQUIRE(full.exit_code == 0, full.err);
  std::vector<std::string> argv = args;
  argv.insert(argv.end(), {"--out", out.string()});
  const pid_t pid = startCli(argv);
  BOOST_TEST_REQUIRE(pid > 0);
  bool ready = false;
  for (int k = 0; k < 6000 && !ready; ++k) {
    std::ifstream in(out / "checkpoint.json");  // written atomically: whole or absent
    if (in) {
      const json c = json::parse(in, nullptr, false);
      ready = !c.is_discarded() && interrupt_now(c);
    }
    if (!ready) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  BOOST_TEST_REQUIRE(ready);
  BOOST_TEST_REQUIRE(::kill(pid, SIGINT) == 0);
  const int status = waitExit(pid, 60);
  BOOST_TEST_REQUIRE(status != -1);
  BOOST_TEST_REQUIRE(WIFEXITED(status));
  BOOST_TEST_REQUIRE(WEXITSTATUS(status) == 130, "the run ended before the signal arrived?");
  BOOST_TEST(!fs::exists(out / "summary.json"));
  const auto resumed = runCli(common + "--out '" + out.string() + "' --resume");
  BOOST_TEST_REQUIRE(resumed.exit_code == 0, resumed.err);
  BOOST_TEST(text(ref / "running.csv") == text(out / "running.csv"));
  return {json::parse(text(ref / "summary.json")), json::parse(text(out / "summary.json"))};
}

}  // namespace

BOOST_AUTO_TEST_CASE(end_to_end_run_directory) {
  const auto out = impactkit::test::scratchPath("cli_lyapunov", "run");
  const auto r = runCli(
      "lyapunov --example double-mass --t-end 60 --transient 10 --observer "
      "--observer-interval 1 --out '" +
      out.string() + "'");
  BOOST_TEST_REQUIRE(r.exit_code == 0, r.err);
  BOOST_TEST(r.err.find("lyapunov: exponents (1/s)") != std::string::npos, r.err);
  const json s = json::parse(text(out / "summary.json"));
  BOOST_TEST(s["run"]["status"] == "complete");
  BOOST_TEST(s["run"]["command_line"].get<std::string>().find("impactkit lyapunov") == 0u);
  const auto& sp = s["spectrum"];
  BOOST_TEST_REQUIRE(sp["exponents"].size() == 4u);
  BOOST_TEST(sp["windows"]["estimates"].size() == 10u);
  BOOST_TEST(sp["finite_time_largest"]["histogram_counts"].size() == 30u);
  for (const auto& x : sp["exponents"])
    BOOST_TEST((x.is_number() || x == "-inf"), x.dump());  // never NaN / null
  BOOST_TEST(sp.contains("kaplan_yorke_dimension"));
  BOOST_TEST(s["observer"]["error_exponent"].is_number());
  BOOST_TEST(s["observer"]["V_decay_rate"].get<double>() ==
             -2.0 * s["observer"]["error_exponent"].get<double>());
  // running.csv: the header and one line per interval after the transient.
  BOOST_TEST(impactkit::test::lineCount(text(out / "running.csv")) == 1 + 100);
  BOOST_TEST(fs::file_size(out / "figure.png") > 1000u);
  BOOST_TEST(fs::exists(out / "figure.svg"));
}

// SIGINT mid-run: exit 130 with the checkpoint kept; --resume finishes with the spectrum of the
// uninterrupted run to the last bit.
BOOST_AUTO_TEST_CASE(resume_after_interrupt_gives_the_same_summary) {
  const auto summaries =
      interruptAndResume("spectrum",
                         {"lyapunov", "--example", "double-mass", "--t-end", "20000", "--transient",
                          "10", "--checkpoint-every", "200", "--no-figure", "--quiet"},
                         [](const json&) { return true; });
  const json& a = summaries.first;
  const json& b = summaries.second;
  BOOST_TEST(b["run"].contains("resumed_from_t"));
  BOOST_TEST(a["spectrum"] == b["spectrum"], a["spectrum"]["exponents"].dump()
                                                 << " vs " << b["spectrum"]["exponents"].dump());
}

// The same with --observer, interrupted inside the observer's phase (its checkpoint holds the
// finished spectrum and the observer's progress): the resumed run continues the observer's
// segments and ends with the uninterrupted run's spectrum and observer exponent, bit for bit.
BOOST_AUTO_TEST_CASE(resume_inside_the_observer_phase_gives_the_same_observer_exponent) {
  const auto summaries = interruptAndResume(
      "observer",
      {"lyapunov", "--example", "double-mass", "--t-end", "4000", "--transient", "10", "--observer",
       "--observer-interval", "1", "--no-figure", "--quiet"},
      [](const json& c) {
        return c.contains("observer") && c["observer"]["next_segment"].get<std::size_t>() > 0;
      });
  const json& a = summaries.first;
  const json& b = summaries.second;
  BOOST_TEST(b["run"].contains("resumed_from_t"));
  BOOST_TEST(a["spectrum"] == b["spectrum"]);
  BOOST_TEST_REQUIRE(a.contains("observer"));
  BOOST_TEST(a["observer"] == b["observer"], a["observer"]["error_exponent"].dump()
                                                 << " vs "
                                                 << b["observer"]["error_exponent"].dump());
}

BOOST_AUTO_TEST_CASE(bad_input_names_its_flag) {
  const auto out = impactkit::test::scratchPath("cli_lyapunov", "bad");
  const std::string base =
      "lyapunov --example double-mass --t-end 20 --no-figure --quiet --out '" + out.string() + "' ";
  const std::vector<std::pair<std::string, std::string>> cases{
      {"--renormalise 0", "--renormalise:"},
      {"--exponents 5", "--exponents:"},
      {"--windows 1", "--windows:"},
      {"--ft-intervals 0", "--ft-intervals:"},
      {"--bins 0", "--bins:"},
      {"--checkpoint-every -1", "--checkpoint-every:"},
      {"--observer --observer-interval 0", "--observer-interval:"},
      {"--integrator timestep", "--integrator:"},
      {"--resume", "--resume:"},
  };
  for (const auto& [args, flag] : cases) {
    const auto r = runCli(base + args);
    BOOST_TEST(r.exit_code == 2, args << ": " << r.err);
    BOOST_TEST(r.err.find(flag) != std::string::npos, args << ": " << r.err);
  }
}
