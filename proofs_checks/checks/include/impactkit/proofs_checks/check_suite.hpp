#pragma once
/// \file
/// \brief `impactkit check`: every claim of the paper checked numerically on one system, and the
/// certification report (report.md with pictures, report.json) that collects them.

#include <atomic>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "impactkit/core/model/linear_lagrangian_system.hpp"
#include "impactkit/laws/errors.hpp"
#include "impactkit/proofs_checks/check_result.hpp"

namespace impactkit::proofs_checks {

/// The checks, in report order.
[[nodiscard]] const std::vector<std::string>& checkNames();

struct CheckSuiteOptions {
  double t_end = 200.0;  ///< horizon of the master, observer and Theorem 1 runs
  int samples = 2000;    ///< sampled impacts / pairs for the law checks
  std::uint64_t seed = 1;
  std::vector<std::string> only;  ///< empty: every check
  std::filesystem::path out;      ///< report.md, report.json, and one folder of pictures per run
  /// Progress: (checks done, checks to run), once with 0 and after every check, from the
  /// calling thread; the library draws nothing (cli/progress.hpp does).
  std::function<void(std::size_t done, std::size_t total)> on_progress;
  /// A front end's interrupt (null: none), polled before every check and at every sample of
  /// the observer check's run: set, runCheckSuite throws StudyInterrupted
  /// (impactkit/proofs_checks/study_interrupted.hpp) and the caller writes no report.
  const std::atomic<bool>* stop = nullptr;
};

/// What a front end checks before running the suite (the CLI's `check` and Python's
/// impactkit.check): t_end finite and > 0 (laws::InputError, field "check_suite.t_end"),
/// samples >= 1 ("check_suite.samples") and, unless `force`, the run limits of the suite's
/// largest run, the observer over t_end on the default output grid (analysis::RunTooLarge, field
/// "t_end": the horizon is the one option that sets it).
void checkCheckSuiteOptions(const core::LinearLagrangianSystem& system,
                            const CheckSuiteOptions& options, bool force);

/// Runs the checks; throws laws::InputError (field "check_suite.only") for an unknown name in
/// `only`, StudyInterrupted when options.stop is set (the observer check's run directory then
/// holds a run stopped at a sample, summary.json "interrupted").
[[nodiscard]] std::vector<CheckResult> runCheckSuite(const core::LinearLagrangianSystem& system,
                                                     const CheckSuiteOptions& options);

/// Writes out/report.md and out/report.json atomically.
/// Every file `check` may write in its directory (report.json, report.md, the observer/ run),
/// for analysis::prepareOutputDirectory.
[[nodiscard]] std::vector<std::string> checkSuiteFiles();

void writeCheckReport(const core::LinearLagrangianSystem& system, const CheckSuiteOptions& options,
                      const std::vector<CheckResult>& results);

}  // namespace impactkit::proofs_checks
