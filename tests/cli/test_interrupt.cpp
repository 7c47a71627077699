// SIGINT/SIGTERM on `impactkit observe`: the run stops cleanly, trajectory.csv keeps whole
// lines, summary.json says "interrupted" with the time reached, the exit status is 128 + signo
// (the shell's convention: 130, 143); on certify and check: no report is written.

#define BOOST_TEST_MODULE cli.interrupt
#include <boost/test/unit_test.hpp>

#include <sys/wait.h>

#include <signal.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "cli/cli_runner.hpp"
#include "cli/output_checks.hpp"

namespace fs = std::filesystem;
using namespace impactkit::test;

namespace {

/// True once `file` has more than `n` newlines, reading no further than that: the run writes
/// its trajectory at ~100 MB/s, so counting the whole file at every poll fell behind the run
/// (the signal then came after it had finished).
bool hasMoreLinesThan(const fs::path& file, std::size_t n) {
  std::ifstream in(file);
  std::string line;
  std::size_t lines = 0;
  while (lines <= n && std::getline(in, line)) lines += !in.eof();
  return lines > n;
}

/// True once the process `pid` catches `signo` (its handler installed: /proc/PID/status, SigCgt),
/// waiting at most `seconds`: the signal is then sent into the phase under test, never into the
/// process's start-up (where the default disposition would kill it).
bool waitForHandler(pid_t pid, int signo, int seconds) {
  for (int k = 0; k < seconds * 100; ++k) {
    std::ifstream status("/proc/" + std::to_string(pid) + "/status");
    std::string line;
    while (std::getline(status, line)) {
      if (line.rfind("SigCgt:", 0) != 0) continue;
      const unsigned long long mask = std::stoull(line.substr(7), nullptr, 16);
      if ((mask >> (signo - 1)) & 1ULL) return true;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return false;
}

double lastTime(const std::string& csv) {
  const auto end = csv.find_last_of('\n', csv.size() - 2);
  return std::stod(csv.substr(end + 1));
}

void interruptObserve(int signo, const std::string& name) {
  const auto dir = scratchDirectory("interrupt_" + name);
  const auto err = dir / "stderr.txt";
  const auto out = dir / "run";
  const pid_t pid =
      startCli({"observe", "--example", "double-mass", "--t-end", "100000", "--integrator", "exact",
                "--no-figure", "--quiet", "--force", "--out", out.string()},
               err);
  BOOST_TEST_REQUIRE(pid > 0);
  const auto csv_path = out / "trajectory.csv";
  // The signal goes in once the trajectory has passed the first impact (t = 3.117 s; the grid
  // is 0.01 s, so 500 lines reach t >= 4.9 s): events.csv then holds it whatever the scheduler
  // does between this poll and the kill. (Waiting for 100 lines, t >= 1 s, flaked under load:
  // a signal at t < 3.117 s left events.csv with its header only.)
  constexpr std::size_t kLinesPastFirstImpact = 500;
  for (int k = 0; k < 1200 && !hasMoreLinesThan(csv_path, kLinesPastFirstImpact); ++k)
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  BOOST_TEST_REQUIRE(hasMoreLinesThan(csv_path, kLinesPastFirstImpact), "the run passed t = 4.9 s");
  BOOST_TEST_REQUIRE(waitForHandler(pid, signo, 60), "the run polls the signal");
  BOOST_TEST_REQUIRE(::kill(pid, signo) == 0);
  const int status = waitExit(pid, 60);
  BOOST_TEST_REQUIRE(status != -1, "the run ended after " << name);
  BOOST_TEST(WIFEXITED(status), "exited (not killed by the signal)");
  BOOST_TEST(WEXITSTATUS(status) == 128 + signo);

  const std::string message = readText(err);
  BOOST_TEST(lineCount(message) == 1, message);
  BOOST_TEST(message.find(name) != std::string::npos, message);
  BOOST_TEST(message.find("last good state t = ") != std::string::npos, message);

  const std::string csv = readText(csv_path);
  std::size_t lines = 0;
  std::string problem;
  BOOST_TEST(wholeCsv(csv, lines, problem), problem);
  BOOST_TEST(lines > kLinesPastFirstImpact);
  const auto summary = readJson(out / "summary.json");
  BOOST_TEST(summary["status"] == "interrupted");
  BOOST_TEST(summary["command"] == "observe");
  BOOST_TEST(summary["t_end"].get<double>() == 100000.0);
  // The summary's t_reached is the last line of the trajectory; both stop well before t_end.
  BOOST_TEST(summary["t_reached"].get<double>() == lastTime(csv));
  BOOST_TEST(summary["t_reached"].get<double>() < 100000.0);
  BOOST_TEST(summary["samples"].get<std::size_t>() == lines - 1);
  // events.csv: the events up to the stop, in whole lines, as many as the summary says.
  const std::string events = readText(out / "events.csv");
  std::size_t event_lines = 0;
  BOOST_TEST(wholeCsv(events, event_lines, problem), problem);
  BOOST_TEST(event_lines >= 2u, "the first impact, t = 3.117 s, is before the signal");
  BOOST_TEST(summary["events_streamed"].get<std::size_t>() + 1 == event_lines);
  fs::remove_all(dir);
}

/// certify and check: SIGINT once the study owns its directory (created after the system
/// loaded) and catches the signal; the study stops at its next sample, sweep column or check:
/// exit 130, one line, no report written.
void interruptStudy(std::vector<std::string> args, const std::string& name) {
  const auto dir = scratchDirectory("interrupt_" + name);
  const auto err = dir / "stderr.txt";
  const auto out = dir / "study";
  args.insert(args.end(), {"--quiet", "--out", out.string()});
  const pid_t pid = startCli(args, err);
  BOOST_TEST_REQUIRE(pid > 0);
  for (int k = 0; k < 6000 && !fs::exists(out); ++k)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  BOOST_TEST_REQUIRE(fs::exists(out), "the study created its directory");
  BOOST_TEST_REQUIRE(waitForHandler(pid, SIGINT, 60), "the study polls the signal");
  BOOST_TEST_REQUIRE(::kill(pid, SIGINT) == 0);
  const int status = waitExit(pid, 60);  // uninterrupted, either runs for tens of seconds
  BOOST_TEST_REQUIRE(status != -1, name << " ended after SIGINT");
  BOOST_TEST(WIFEXITED(status), "exited (not killed by the signal)");
  BOOST_TEST(WEXITSTATUS(status) == 130);
  const std::string message = readText(err);
  BOOST_TEST(lineCount(message) == 1, message);
  // "impactkit: SIGINT: <the phase stopped>: interrupted; no report written in DIR".
  BOOST_TEST(message.rfind("impactkit: SIGINT: ", 0) == 0, message);
  BOOST_TEST(
      message.find(": interrupted; no report written in " + out.string()) != std::string::npos,
      message);
  BOOST_TEST(!fs::exists(out / "report.json"));
  BOOST_TEST(!fs::exists(out / "report.md"));
  fs::remove_all(dir);
}

}  // namespace

BOOST_AUTO_TEST_CASE(sigint_stops_certify_and_check_before_their_reports) {
  // The restitution sweep at 401 x 401 points (about 30 s uninterrupted); the check suite over
  // t_end = 2000 s (about 20 s).
  interruptStudy({"certify", "--example", "double-mass", "--samples", "1000", "--sweep",
                  "--sweep-resolution", "401"},
                 "certify");
  interruptStudy({"check", "--example", "double-mass", "--t-end", "2000"}, "check");
}

BOOST_AUTO_TEST_CASE(sigint_stops_observe_cleanly) {
  interruptObserve(SIGINT, "SIGINT");
}

BOOST_AUTO_TEST_CASE(sigterm_stops_observe_cleanly) {
  interruptObserve(SIGTERM, "SIGTERM");
}

// Issue 14: a large system file is parsed by one yaml-cpp call of seconds that polls nothing; a
// signal then must still end the run at once (cli/interrupt.hpp, LoadPhase). The f = 500 beam
// (2.3 MB of YAML) takes seconds to load; the bound below only guards against a hang.
BOOST_AUTO_TEST_CASE(signal_while_loading_a_large_system_ends_the_run) {
  const auto dir = scratchDirectory("interrupt_load");
  const auto big = dir / "beam500.yaml";
  {
    const auto r = runCli("example beam --modes 500");
    BOOST_TEST_REQUIRE(r.exit_code == 0, r.err);
    std::ofstream(big) << r.out;
  }
  for (const int signo : {SIGTERM, SIGINT}) {
    for (const std::string command : {"impact", "observe"}) {
      const auto err = dir / "stderr.txt";
      const std::vector<std::string> args =
          command == "impact"
              ? std::vector<std::string>{"impact", "--system", big.string(), "--gamma-minus", "-1"}
              : std::vector<std::string>{"observe",
                                         "--system",
                                         big.string(),
                                         "--t-end",
                                         "1",
                                         "--integrator",
                                         "exact",
                                         "--no-figure",
                                         "--quiet",
                                         "--out",
                                         (dir / "run").string()};
      const pid_t pid = startCli(args, err);
      BOOST_TEST_REQUIRE(pid > 0);
      BOOST_TEST_REQUIRE(waitForHandler(pid, signo, 30), command << ": catches the signal");
      BOOST_TEST_REQUIRE(::kill(pid, signo) == 0);
      const int status = waitExit(pid, 30);
      BOOST_TEST_REQUIRE(status != -1, command << ": ended after the signal");
      BOOST_TEST(WIFEXITED(status), command << ": exited (not killed by the signal)");
      BOOST_TEST(WEXITSTATUS(status) == 128 + signo, command);
      const std::string message = readText(err);
      BOOST_TEST(lineCount(message) == 1, message);
      BOOST_TEST(message.find(signo == SIGTERM ? "SIGTERM" : "SIGINT") != std::string::npos,
                 message);
      BOOST_TEST(message.find("while loading") != std::string::npos, message);
      BOOST_TEST(!fs::exists(dir / "run" / "summary.json"), "nothing was written");
    }
  }
  fs::remove_all(dir);
}

// Issue 14: the first output interval of a large system under CVODE is one CVode call of many
// internal steps with no sample in between (the f = 500 beam's first 0.01 s ignored a SIGTERM
// for minutes). CVODE's callbacks poll the flag (core::RunHooks::stop): the run ends within one
// callback, exit 143, with whole files. No clock is read but the safety timeout: --max-step
// 1e-9 puts the first sample after t = 0 (the report time t = 1, analysis::reportTimes) 1e9
// steps away, so a run that polled the flag only at samples would go on until CVODE's cap of
// IntegratorOptions::max_internal_steps = 1e5 steps between two outputs (t = 1e-4, before any
// impact) and end as a numerical failure: exit 3, summary "incomplete". With the callbacks'
// polling removed it did, 15 s after the signal here, well within the 600 s the test waits
// (and the signal, sent milliseconds after trajectory.csv appears, lands well inside those 15 s).
// (At the automatic step the same run instead stops at its first impact's sample, 16 s after
// the signal, with the same files as a prompt stop: the sample sink checks the flag before
// recording, so only the step cap makes the difference visible.)
BOOST_AUTO_TEST_CASE(sigterm_during_the_first_cvode_step_of_a_large_system) {
  const auto dir = scratchDirectory("interrupt_first_step");
  const auto big = dir / "beam100.yaml";
  {
    const auto r = runCli("example beam --modes 100 --contacts 4");
    BOOST_TEST_REQUIRE(r.exit_code == 0, r.err);
    std::ofstream(big) << r.out;
  }
  const auto err = dir / "stderr.txt";
  const auto out = dir / "run";
  // --dt-output = t_end: the only samples are t = 0, the report time t = 1 and t_end.
  const pid_t pid =
      startCli({"simulate", "--system", big.string(), "--t-end", "2", "--dt-output", "2",
                "--max-step", "1e-9", "--no-figure", "--quiet", "--force", "--out", out.string()},
               err);
  BOOST_TEST_REQUIRE(pid > 0);
  // The run phase has begun (loading is over) once its trajectory.csv exists.
  for (int k = 0; k < 6000 && !fs::exists(out / "trajectory.csv"); ++k)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  BOOST_TEST_REQUIRE(fs::exists(out / "trajectory.csv"));
  BOOST_TEST_REQUIRE(waitForHandler(pid, SIGTERM, 60));
  BOOST_TEST_REQUIRE(::kill(pid, SIGTERM) == 0);
  const int status = waitExit(pid, 600);  // the safety timeout (see above)
  BOOST_TEST_REQUIRE(status != -1, "the run ended after SIGTERM");
  BOOST_TEST(WIFEXITED(status), "exited (not killed by the signal)");
  BOOST_TEST(WEXITSTATUS(status) == 143);
  const std::string message = readText(err);
  BOOST_TEST(lineCount(message) == 1, message);
  BOOST_TEST(message.find("SIGTERM") != std::string::npos, message);
  BOOST_TEST(message.find("while loading") == std::string::npos, "signalled in the run phase");
  const auto summary = readJson(out / "summary.json");
  BOOST_TEST(summary["status"] == "interrupted");
  // The signal may land before the t = 0 sample (the engine's set-up): then no t_reached; else
  // t = 0 is the last sample (the next one is t = 1).
  if (!summary["t_reached"].is_null()) BOOST_TEST(summary["t_reached"].get<double>() == 0.0);
  std::size_t lines = 0;
  std::string problem;
  BOOST_TEST(wholeCsv(readText(out / "trajectory.csv"), lines, problem), problem);
  BOOST_TEST(lines <= 2u, "the header and at most the t = 0 sample");
  BOOST_TEST(wholeCsv(readText(out / "events.csv"), lines, problem), problem);
  fs::remove_all(dir);
}
