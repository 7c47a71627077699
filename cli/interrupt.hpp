#pragma once
// SIGINT/SIGTERM for the long-running subcommands (simulate, observe, montecarlo): the handler
// only records the signal; the run polls the flag, stops cleanly with what was done kept, and
// the subcommand exits with 128 + the signal number (the shell's convention).

#include <atomic>
#include <string>

#include "impactkit/analysis/run_directory.hpp"
#include "impactkit/core/model/linear_lagrangian_system.hpp"
#include "run_options.hpp"

namespace impactkit::cli {

/// Installs the SIGINT and SIGTERM handlers (idempotent) and returns the flag they set. The flag
/// is the one piece of process-wide state of the toolkit: a signal handler can reach no other.
[[nodiscard]] const std::atomic<bool>& installInterruptHandlers();

/// While alive (the system's loading, parsing, validation and factorisations: yaml-cpp's parse of
/// a large file is one call of many seconds that polls nothing, and nothing is written yet), a
/// SIGINT/SIGTERM ends the process at once: one line on stderr, exit 128 + signo. Installs the
/// handlers. Nests; only on the main thread.
class LoadPhase {
 public:
  LoadPhase();
  ~LoadPhase();
  LoadPhase(const LoadPhase&) = delete;
  LoadPhase& operator=(const LoadPhase&) = delete;
};

/// The signal that set the flag (SIGINT, SIGTERM), 0 if none arrived.
[[nodiscard]] int interruptSignal();

/// 128 + interruptSignal(): the exit code of an interrupted run (130 for SIGINT, 143 for SIGTERM).
[[nodiscard]] int interruptExitCode();

/// A study stopped by the flag before writing its report (certify, check): one line on stderr,
/// "impactkit: SIGINT: <what>; no report written in DIR", and returns interruptExitCode().
[[nodiscard]] int reportStudyInterrupted(const std::string& what, const std::string& dir);

/// simulate/observe: runs `request` with the interrupt flag installed and returns the exit code:
/// reportRun's 0, or 128 + signo for an interrupted run, with one line on stderr (the partial
/// output stays in the directory). A numerical failure (analysis::RunFailed) passes through to
/// main.cpp, which maps it to 3.
[[nodiscard]] int runInterruptibly(const core::LinearLagrangianSystem& system,
                                   analysis::RunRequest request, const RunOptions& options);

}  // namespace impactkit::cli
