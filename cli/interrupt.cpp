#include "interrupt.hpp"

#include <unistd.h>

#include <csignal>
#include <cstring>
#include <iostream>

namespace impactkit::cli {

namespace {

// Lock-free atomics and sig_atomic_t are what a signal handler may touch (C++20 [support.signal]).
std::atomic<bool> g_stop{false};
volatile std::sig_atomic_t g_signal = 0;
// Inside a LoadPhase: nothing is written yet, so a signal ends the process at once.
std::atomic<int> g_load_depth{0};
// installInterruptHandlers was called: the command polls the flag (else a LoadPhase restores the
// default disposition when it ends, so that a command that never polls stays killable).
bool g_polled = false;

/// The line of a signal during a LoadPhase, written with write(2) (async-signal-safe).
void writeLoadLine(int signo) {
  const char* line = signo == SIGTERM
                         ? "impactkit: SIGTERM: interrupted while loading, validating or "
                           "factorising the system (nothing was written)\n"
                         : "impactkit: SIGINT: interrupted while loading, validating or "
                           "factorising the system (nothing was written)\n";
  const ssize_t ignored = ::write(STDERR_FILENO, line, std::strlen(line));
  (void)ignored;
}

extern "C" void onInterrupt(int signo) {
  if (g_load_depth.load() > 0) {
    writeLoadLine(signo);
    ::_exit(128 + signo);
  }
  if (g_stop.load()) {
    // A second signal: the run did not reach a point where it checks the flag (it checks at
    // every sample), so end it the default way rather than never (signal and raise are
    // async-signal-safe).
    std::signal(signo, SIG_DFL);
    std::raise(signo);
    return;
  }
  g_signal = signo;
  g_stop.store(true);
}

}  // namespace

const std::atomic<bool>& installInterruptHandlers() {
  static_assert(std::atomic<bool>::is_always_lock_free, "a signal handler needs a lock-free flag");
  g_polled = true;
  std::signal(SIGINT, onInterrupt);
  std::signal(SIGTERM, onInterrupt);
  return g_stop;
}

LoadPhase::LoadPhase() {
  static_assert(std::atomic<int>::is_always_lock_free, "a signal handler needs a lock-free count");
  if (g_load_depth.fetch_add(1) == 0 && !g_polled) {
    std::signal(SIGINT, onInterrupt);
    std::signal(SIGTERM, onInterrupt);
  }
}

LoadPhase::~LoadPhase() {
  if (g_load_depth.fetch_sub(1) == 1 && !g_polled && g_signal == 0) {
    std::signal(SIGINT, SIG_DFL);
    std::signal(SIGTERM, SIG_DFL);
  }
}

int interruptSignal() {
  return static_cast<int>(g_signal);
}

int interruptExitCode() {
  return 128 + interruptSignal();
}

int reportStudyInterrupted(const std::string& what, const std::string& dir) {
  std::cerr << "impactkit: " << (interruptSignal() == SIGTERM ? "SIGTERM" : "SIGINT") << ": "
            << oneLine(what) << "; no report written in " << dir << '\n';
  return interruptExitCode();
}

int runInterruptibly(const core::LinearLagrangianSystem& system, analysis::RunRequest request,
                     const RunOptions& options) {
  request.stop = &installInterruptHandlers();
  setPhase("running and writing " + request.out_dir.string());
  try {
    return reportRun(analysis::runToDirectory(system, request), options);
  } catch (const analysis::RunInterrupted& e) {
    const int signo = interruptSignal();
    std::cerr << "impactkit: " << (signo == SIGTERM ? "SIGTERM" : "SIGINT") << ": "
              << oneLine(e.what()) << '\n';
    return interruptExitCode();
  }  // RunFailed: exit 3, in main.cpp with every other code
}

}  // namespace impactkit::cli
