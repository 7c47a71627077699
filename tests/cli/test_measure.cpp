#define BOOST_TEST_MODULE cli.measure
#include <boost/test/unit_test.hpp>

#include <filesystem>
#include <string>

#include "cli_runner.hpp"
#include "scratch_path.hpp"
#include "text_file.hpp"

using impactkit::test::readText;
using impactkit::test::runCli;
namespace fs = std::filesystem;

namespace {
fs::path scratch(const std::string& name) {
  return impactkit::test::scratchPath("cli_measure", name);
}
std::string q(const fs::path& p) {
  std::string s(1, '\'');
  s.append(p.string()).push_back('\'');
  return s;
}
const std::string kSystem = "--example double-mass --t-end 30 --integrator exact";
}  // namespace

BOOST_AUTO_TEST_CASE(zero_noise_then_observe_events_is_the_noiseless_replay_bit_for_bit) {
  const auto dir = scratch("zero");
  fs::create_directories(dir);
  const auto m = runCli("measure " + kSystem + " --quiet --out " + q(dir / "m.csv"));
  BOOST_TEST_REQUIRE(m.exit_code == 0, m.err);
  BOOST_TEST(m.err.empty());
  for (const char* f : {"m.csv", "m.truth.csv", "m.record.csv"}) BOOST_TEST(fs::exists(dir / f));
  BOOST_TEST(readText(dir / "m.csv") == readText(dir / "m.truth.csv"));
  // The truth is simulate's events.csv (a second path to the master's log).
  const auto s = runCli("simulate " + kSystem + " --quiet --no-figure --out " + q(dir / "sim"));
  BOOST_TEST_REQUIRE(s.exit_code == 0, s.err);
  BOOST_TEST(readText(dir / "m.truth.csv") == readText(dir / "sim" / "events.csv"));
  // observe --events on the measured log and on the true log: the same trajectory.csv (the
  // slave's states on the grid and at every event) byte for byte.
  const auto a = runCli("observe " + kSystem + " --quiet --no-figure --events " + q(dir / "m.csv") +
                        " --out " + q(dir / "a"));
  const auto b = runCli("observe " + kSystem + " --quiet --no-figure --events " +
                        q(dir / "sim" / "events.csv") + " --out " + q(dir / "b"));
  BOOST_TEST_REQUIRE(a.exit_code == 0, a.err);
  BOOST_TEST_REQUIRE(b.exit_code == 0, b.err);
  const auto ta = readText(dir / "a" / "trajectory.csv");
  BOOST_TEST(ta.size() > 1000u);
  BOOST_TEST(ta == readText(dir / "b" / "trajectory.csv"));
}

BOOST_AUTO_TEST_CASE(a_noisy_log_is_reproducible_and_observe_events_accepts_it) {
  const auto dir = scratch("noisy");
  fs::create_directories(dir);
  const std::string noise =
      " --jitter 1e-4 --latency 1e-5 --clock 1e-4 --miss 0.05 --dead-time 1e-3 --false-rate 0.1 "
      "--swap 0.05 --seed 9 --quiet";
  const auto m1 = runCli("measure " + kSystem + noise + " --out " + q(dir / "m1.csv"));
  const auto m2 = runCli("measure " + kSystem + noise + " --out " + q(dir / "m2.csv"));
  BOOST_TEST_REQUIRE(m1.exit_code == 0, m1.err);
  BOOST_TEST_REQUIRE(m2.exit_code == 0, m2.err);
  BOOST_TEST(readText(dir / "m1.csv") == readText(dir / "m2.csv"));
  BOOST_TEST(readText(dir / "m1.record.csv") == readText(dir / "m2.record.csv"));
  BOOST_TEST(readText(dir / "m1.csv") != readText(dir / "m1.truth.csv"));
  // From the file instead of the master: the same corrupted log.
  const auto m3 = runCli("measure --example double-mass --events " + q(dir / "m1.truth.csv") +
                         " --t-end 30" + noise + " --out " + q(dir / "m3.csv"));
  BOOST_TEST_REQUIRE(m3.exit_code == 0, m3.err);
  BOOST_TEST(readText(dir / "m3.csv") == readText(dir / "m1.csv"));
  const auto o = runCli("observe " + kSystem + " --quiet --no-figure --events " +
                        q(dir / "m1.csv") + " --out " + q(dir / "o"));
  BOOST_TEST(o.exit_code == 0, o.err);
  // The summary line names what happened.
  const auto v = runCli("measure " + kSystem + " --miss 0.5 --seed 3 --out " + q(dir / "v.csv"));
  BOOST_TEST_REQUIRE(v.exit_code == 0, v.err);
  BOOST_TEST(v.err.find(" missed, ") != std::string::npos, v.err);
}
