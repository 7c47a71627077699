// impactkit check, the run (in the plugin impactkit-certify.so, cli/proofs_plugin.hpp): every
// claim of the paper checked on one system, in one report.

#include <fmt/format.h>

#include <cmath>
#include <iostream>
#include <sstream>

#include "cli_support.hpp"
#include "impactkit/analysis/atomic_file.hpp"
#include "impactkit/proofs_checks/check_suite.hpp"
#include "impactkit/proofs_checks/study_interrupted.hpp"
#include "interrupt.hpp"
#include "progress.hpp"
#include "proofs_plugin.hpp"

namespace impactkit::cli {
namespace {

int runCheck(CheckOptions& o) {
  const auto system = o.source.load();
  // --t-end, --samples and the run limits (shared with Python).
  proofs_checks::checkCheckSuiteOptions(system, o.suite, o.force);
  checkOutOption(o.out);
  o.suite.out = o.out;
  o.suite.only.clear();
  if (!o.only.empty()) {
    std::stringstream ss(o.only);
    std::string item;
    while (std::getline(ss, item, ',')) o.suite.only.push_back(item);
  }
  analysis::prepareOutputDirectory(o.suite.out, proofs_checks::checkSuiteFiles());
  std::vector<proofs_checks::CheckResult> results;
  o.suite.stop = &installInterruptHandlers();  // polled between checks and in the observer run
  try {
    Progress progress("check", "checks", o.quiet);
    o.suite.on_progress = progress.sink();
    results = proofs_checks::runCheckSuite(system, o.suite);
  } catch (const proofs_checks::StudyInterrupted& e) {
    return reportStudyInterrupted(e.what(), o.out);
  }
  proofs_checks::writeCheckReport(system, o.suite, results);
  bool failed = false;
  for (const auto& r : results) {
    std::cout << fmt::format("{:<22} {}\n", r.name, proofs_checks::toString(r.status));
    failed = failed || r.status == proofs_checks::CheckStatus::Fail;
  }
  return failed ? kCheckFailed : kOk;
}

}  // namespace
}  // namespace impactkit::cli

extern "C" __attribute__((visibility("default"))) int impactkit_run_check(
    impactkit::cli::CheckOptions& o) {
  return impactkit::cli::runCheck(o);
}
