#pragma once
// Runs the real impactkit executable for CLI tests: stdout, stderr and the exit code.

#include <sys/wait.h>

#include <unistd.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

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

/// Number of lines in a text (a final newline does not start a new line).
inline int lineCount(const std::string& text) {
  int n = 0;
  for (char c : text) n += c == '\n';
  return n + (!text.empty() && text.back() != '\n');
}

}  // namespace impactkit::test
