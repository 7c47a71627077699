#include "interrupt.hpp"

#include <csignal>
#include <iostream>

namespace impactkit::cli {

namespace {

// Lock-free atomics and sig_atomic_t are what a signal handler may touch (C++20 [support.signal]).
std::atomic<bool> g_stop{false};
volatile std::sig_atomic_t g_signal = 0;

extern "C" void onInterrupt(int signo) {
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
  std::signal(SIGINT, onInterrupt);
  std::signal(SIGTERM, onInterrupt);
  return g_stop;
}

int interruptSignal() {
  return static_cast<int>(g_signal);
}

int interruptExitCode() {
  return 128 + interruptSignal();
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
