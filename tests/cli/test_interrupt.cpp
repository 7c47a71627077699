// SIGINT/SIGTERM on `impactkit observe`: the run stops cleanly, trajectory.csv keeps whole
// lines, summary.json says "interrupted" with the time reached, the exit status is 128 + signo
// (the shell's convention: 130, 143).

#define BOOST_TEST_MODULE cli.interrupt
#include <boost/test/unit_test.hpp>

#include <sys/wait.h>

#include <fcntl.h>
#include <signal.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <string>
#include <thread>
#include <vector>

#include "cli/cli_runner.hpp"
#include "cli/output_checks.hpp"

namespace fs = std::filesystem;
using namespace impactkit::test;

namespace {

/// Starts the CLI with `args` (stdout to /dev/null, stderr to `err`); returns its pid.
pid_t startCli(const std::vector<std::string>& args, const fs::path& err) {
  std::vector<std::string> argv_text{IMPACTKIT_CLI};
  argv_text.insert(argv_text.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& a : argv_text) argv.push_back(a.data());
  argv.push_back(nullptr);
  const pid_t pid = ::fork();
  if (pid == 0) {
    const int out_fd = ::open("/dev/null", O_WRONLY);
    const int err_fd = ::open(err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (out_fd < 0 || err_fd < 0) ::_exit(126);
    ::dup2(out_fd, STDOUT_FILENO);
    ::dup2(err_fd, STDERR_FILENO);
    ::execv(argv[0], argv.data());
    ::_exit(127);
  }
  return pid;
}

std::size_t newlines(const fs::path& file) {
  std::size_t n = 0;
  for (char c : readText(file)) n += c == '\n';
  return n;
}

/// Waits for the child to exit (at most `seconds`); -1 and a SIGKILL if it does not.
int waitExit(pid_t pid, int seconds) {
  int status = 0;
  for (int k = 0; k < seconds * 20; ++k) {
    if (::waitpid(pid, &status, WNOHANG) == pid) return status;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  ::kill(pid, SIGKILL);
  ::waitpid(pid, &status, 0);
  return -1;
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
  for (int k = 0; k < 1200 && (!fs::exists(csv_path) || newlines(csv_path) <= 100); ++k)
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  BOOST_TEST_REQUIRE(newlines(csv_path) > 100u, "the run wrote its first lines");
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
  BOOST_TEST(lines > 100u);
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
  BOOST_TEST(event_lines >= 2u, "the double mass has impacts within the first seconds");
  BOOST_TEST(summary["events_streamed"].get<std::size_t>() + 1 == event_lines);
  fs::remove_all(dir);
}

}  // namespace

BOOST_AUTO_TEST_CASE(sigint_stops_observe_cleanly) {
  interruptObserve(SIGINT, "SIGINT");
}

BOOST_AUTO_TEST_CASE(sigterm_stops_observe_cleanly) {
  interruptObserve(SIGTERM, "SIGTERM");
}
