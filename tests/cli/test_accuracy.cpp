#define BOOST_TEST_MODULE cli.accuracy
#include <boost/test/unit_test.hpp>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "cli_runner.hpp"
#include "scratch_path.hpp"
#include "text_file.hpp"

using impactkit::test::lineCount;
using impactkit::test::runCli;
namespace fs = std::filesystem;

namespace {
fs::path scratch(const std::string& name) {
  return impactkit::test::scratchPath("cli_accuracy", name);
}
using impactkit::test::readText;
std::vector<std::string> lines(const std::string& text) {
  std::vector<std::string> out;
  std::stringstream s(text);
  std::string line;
  while (std::getline(s, line)) out.push_back(line);
  return out;
}
std::vector<std::string> fields(const std::string& line) {
  std::vector<std::string> out;
  std::stringstream s(line);
  std::string f;
  while (std::getline(s, f, ',')) out.push_back(f);
  return out;
}
}  // namespace

BOOST_AUTO_TEST_CASE(accuracy_writes_table_summary_and_plot) {
  const auto dir = scratch("quick");
  const auto r = runCli(
      "accuracy --example double-mass --t-end 5 --rtols 1e-6,1e-8 --steps 1e-3 "
      "--compare-events 10 --observe --out '" +
      dir.string() + "'");
  BOOST_TEST_REQUIRE(r.exit_code == 0, r.err);
  for (const char* f : {"accuracy.csv", "accuracy.md", "summary.json", "accuracy.png",
                        "accuracy.svg", "accuracy.gp"}) {
    BOOST_TEST(fs::exists(dir / f), f);
  }
  // Reference + 2 CVODE + 2 time-stepper rows (one step, two schemes): one progress line each,
  // and the summary ("wrote ..."), all on stderr: the study's result is its files.
  BOOST_TEST(lineCount(r.err) == 6, r.err);
  BOOST_TEST(r.out.empty(), r.out);
  const auto csv = lines(readText(dir / "accuracy.csv"));
  BOOST_TEST_REQUIRE(csv.size() == 6u);
  const auto header = fields(csv[0]);
  BOOST_TEST(header[0] == "label");
  for (std::size_t i = 1; i < csv.size(); ++i) {
    BOOST_TEST(fields(csv[i]).size() == header.size(), csv[i]);  // whole rows, no quoted commas
  }
  BOOST_TEST(fields(csv[1])[0] == "exact (reference)");
  BOOST_TEST(fields(csv[2])[2] == "cvode");
  BOOST_TEST(fields(csv[4])[2] == "timestep");

  // The reference's event count against an independent run of the same master (simulate).
  const auto sim = scratch("sim");
  const auto s = runCli(
      "simulate --example double-mass --t-end 5 --integrator exact --quiet "
      "--no-figure --out '" +
      sim.string() + "'");
  BOOST_TEST_REQUIRE(s.exit_code == 0, s.err);
  const auto events = lines(readText(sim / "events.csv"));
  std::size_t col = 0;
  while (col < header.size() && header[col] != "master_events") ++col;
  BOOST_TEST_REQUIRE(col < header.size());
  BOOST_TEST(std::stoul(fields(csv[1])[col]) == events.size() - 1);  // minus the header line

  std::ifstream in(dir / "summary.json");
  const auto j = nlohmann::json::parse(in);
  BOOST_TEST(j.contains("results"));
  BOOST_TEST(j.contains("run"));
  BOOST_TEST(j["results"]["configurations"].size() == 4u);
  BOOST_TEST(j["results"]["horizon"]["configuration"].get<std::string>() == "cvode rtol=1e-08");
  BOOST_TEST(j["run"]["command_line"].get<std::string>().find("--rtols 1e-6,1e-8") !=
             std::string::npos);
  const auto md = readText(dir / "accuracy.md");
  BOOST_TEST(md.find("Horizon") != std::string::npos);
  BOOST_TEST(md.find("impactkit accuracy") != std::string::npos);
}

// Before the master's first impact (t < 1.1 s for the double mass) no run has an event: the
// event-time panel says so and the figure is still drawn (gnuplot once refused a plot of NaN).
BOOST_AUTO_TEST_CASE(accuracy_figure_without_events) {
  const auto dir = scratch("no_events");
  const auto r =
      runCli("accuracy --example double-mass --t-end 1 --rtols 1e-6 --steps none --out '" +
             dir.string() + "'");
  BOOST_TEST_REQUIRE(r.exit_code == 0, r.err);
  BOOST_TEST(r.err.find("figure failure") == std::string::npos, r.err);
  BOOST_TEST(fs::file_size(dir / "accuracy.png") > 0u);
  BOOST_TEST(readText(dir / "accuracy.gp").find("no event in the compared runs") !=
             std::string::npos);
}

BOOST_AUTO_TEST_CASE(accuracy_bad_options_exit_2) {
  for (const std::string bad : {"--rtols 0", "--compare-events 0", "--steps -1e-3", "--times 9"}) {
    const auto r = runCli(
        "accuracy --example double-mass --t-end 5 --quiet --out /tmp/impactkit_acc_bad " + bad);
    BOOST_TEST(r.exit_code == 2, bad << ": " << r.err);
    BOOST_TEST(lineCount(r.err) == 1, r.err);
    BOOST_TEST(r.err.find(bad.substr(0, bad.find(' '))) != std::string::npos, r.err);
  }
  const auto r = runCli("accuracy --example double-mass --quiet --out /tmp/impactkit_acc_bad");
  BOOST_TEST(r.exit_code == 2);  // --t-end is required
}
