#pragma once
// Runs the real impactkit executable for CLI tests: stdout, stderr and the exit code.

#include <sys/wait.h>

#include <fcntl.h>
#include <signal.h>
#include <unistd.h>

#include <array>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

namespace impactkit::test {

struct CliResult {
  int exit_code = -1;
  std::string out;
  std::string err;
};

/// Runs `IMPACTKIT_CLI <args>` through the shell (args are passed verbatim: quote them), in
/// `directory` when given.
inline CliResult runCli(const std::string& args, const std::string& directory = "") {
  const auto err_file = std::filesystem::temp_directory_path() /
                        ("impactkit_cli_err_" + std::to_string(::getpid()) + ".txt");
  const std::string cd = directory.empty() ? "" : "cd '" + directory + "' && ";
  const std::string command =
      cd + "'" + IMPACTKIT_CLI + "' " + args + " 2>'" + err_file.string() + "'";
  CliResult r;
  FILE* pipe = ::popen(command.c_str(), "r");
  if (!pipe) return r;
  std::array<char, 4096> buffer{};
  std::size_t n = 0;
  while ((n = std::fread(buffer.data(), 1, buffer.size(), pipe)) > 0)
    r.out.append(buffer.data(), n);
  const int status = ::pclose(pipe);
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  std::ifstream in(err_file);
  std::stringstream s;
  s << in.rdbuf();
  r.err = s.str();
  std::filesystem::remove(err_file);
  return r;
}

/// Starts `IMPACTKIT_CLI <args>` as a child process without a shell (stdout to /dev/null,
/// stderr to the file `err`, or to /dev/null when it is empty); returns its pid (the test signals
/// it and collects it with waitExit).
inline pid_t startCli(const std::vector<std::string>& args, const std::filesystem::path& err = {}) {
  std::vector<std::string> argv_text{IMPACTKIT_CLI};
  argv_text.insert(argv_text.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& a : argv_text) argv.push_back(a.data());
  argv.push_back(nullptr);
  const pid_t pid = ::fork();
  if (pid == 0) {
    const int out_fd = ::open("/dev/null", O_WRONLY);
    const int err_fd = err.empty() ? ::open("/dev/null", O_WRONLY)
                                   : ::open(err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (out_fd < 0 || err_fd < 0) ::_exit(126);
    ::dup2(out_fd, STDOUT_FILENO);
    ::dup2(err_fd, STDERR_FILENO);
    ::execv(argv[0], argv.data());
    ::_exit(127);
  }
  return pid;
}

/// Waits for the child `pid` to exit, at most `seconds`; returns its wait status, or -1 after
/// killing it (SIGKILL) when it did not exit in time.
inline int waitExit(pid_t pid, int seconds) {
  int status = 0;
  for (int k = 0; k < seconds * 50; ++k) {
    if (::waitpid(pid, &status, WNOHANG) == pid) return status;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  ::kill(pid, SIGKILL);
  ::waitpid(pid, &status, 0);
  return -1;
}

/// Number of lines in a text (a final newline does not start a new line).
inline int lineCount(const std::string& text) {
  int n = 0;
  for (char c : text) n += c == '\n';
  return n + (!text.empty() && text.back() != '\n');
}

}  // namespace impactkit::test
