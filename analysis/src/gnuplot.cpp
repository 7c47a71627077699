#include "impactkit/analysis/gnuplot.hpp"

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>

#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <sstream>
#include <vector>

#include "impactkit/analysis/atomic_file.hpp"

extern char** environ;

namespace impactkit::analysis {

std::string gnuplotString(std::string_view text) {
  // gnuplot 5.4 does not parse doubled quotes reliably (a literal of four quotes, or one that
  // starts with a doubled quote, is a syntax error), so an apostrophe is the constant "'"
  // concatenated between single-quoted pieces.
  std::string out = "'";
  for (const char c : text) {
    const auto u = static_cast<unsigned char>(c);
    if (c == '\'') {
      out += "'.\"'\".'";
    } else if (u < 0x20 || u == 0x7f) {
      out += ' ';
    } else {
      out += c;
    }
  }
  return out + "'";
}

namespace {

/// The line of gnuplot's log that says what went wrong: the first error line
/// ("name.gp" line N: ...) that is not a warning, else the first non-empty line that is not a
/// warning, else the first non-empty line; control characters removed, at most 300 bytes.
std::string firstErrorLine(const std::filesystem::path& log, const std::string& script_name) {
  std::ifstream in(log, std::ios::binary);
  std::string line, located, other, any;
  const std::string prefix = "\"" + script_name + "\" line ";
  while (std::getline(in, line)) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const auto start = line.find_first_not_of(" \t");
    if (start == std::string::npos) continue;
    line = line.substr(start);
    const bool warning = line.find("warning:") != std::string::npos;
    if (any.empty()) any = line;
    if (!warning && other.empty()) other = line;
    if (!warning && line.rfind(prefix, 0) == 0) {
      located = line;
      break;
    }
  }
  std::string text = !located.empty() ? located : (!other.empty() ? other : any);
  for (char& c : text) {
    if (static_cast<unsigned char>(c) < 0x20) c = ' ';
  }
  if (text.size() > 300) text = text.substr(0, 300) + "...";
  return text;
}

}  // namespace

void runGnuplot(const std::filesystem::path& dir, const std::string& name,
                const std::string& script) {
  const std::string script_name = name + ".gp";
  const std::string log_name = name + ".log";
  const auto script_path = dir / script_name;
  const auto log_path = dir / log_name;
  writeFileAtomically(script_path, script);

  // posix_spawnp: no shell; chdir, the log and /dev/null are set up in the child, so that
  // nothing of dir's name is ever parsed.
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  struct ActionsGuard {
    posix_spawn_file_actions_t* a;
    ~ActionsGuard() { posix_spawn_file_actions_destroy(a); }
  } guard{&actions};
  const std::string dir_string = dir.empty() ? std::string(".") : dir.string();
  int rc = posix_spawn_file_actions_addchdir_np(&actions, dir_string.c_str());
  if (rc == 0) rc = posix_spawn_file_actions_addopen(&actions, 0, "/dev/null", O_RDONLY, 0);
  if (rc == 0) {
    rc = posix_spawn_file_actions_addopen(&actions, 1, log_name.c_str(),
                                          O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  }
  if (rc == 0) rc = posix_spawn_file_actions_adddup2(&actions, 1, 2);
  if (rc != 0) {
    throw GnuplotError("cannot run gnuplot on " + script_path.string() + ": " + std::strerror(rc));
  }
  std::string program = "gnuplot";
  std::string argument = script_name;
  std::vector<char*> argv = {program.data(), argument.data(), nullptr};
  pid_t pid = 0;
  rc = posix_spawnp(&pid, program.c_str(), &actions, nullptr, argv.data(), environ);
  if (rc != 0) {
    throw GnuplotError("cannot run gnuplot on " + script_path.string() + ": " + std::strerror(rc) +
                       (rc == ENOENT ? " (is gnuplot installed and on PATH?)" : ""));
  }
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) {
      throw GnuplotError("gnuplot on " + script_path.string() +
                         ": waitpid failed: " + std::strerror(errno));
    }
  }
  if (WIFEXITED(status) && WEXITSTATUS(status) == 0) return;
  const std::string how = WIFEXITED(status)
                              ? "exit status " + std::to_string(WEXITSTATUS(status))
                              : "killed by signal " + std::to_string(WTERMSIG(status));
  std::string message = firstErrorLine(log_path, script_name);
  if (message.empty()) message = "no message";
  throw GnuplotError("gnuplot failed on " + script_path.string() + " (" + how + "): " + message +
                     "; see " + log_path.string());
}

}  // namespace impactkit::analysis
