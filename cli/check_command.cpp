// impactkit check: every claim of the paper checked on one system, in one report.

#include <fmt/format.h>

#include <cmath>
#include <iostream>
#include <memory>
#include <sstream>

#include "cli_support.hpp"
#include "commands.hpp"
#include "impactkit/analysis/atomic_file.hpp"
#include "impactkit/proofs_checks/check_suite.hpp"
#include "progress.hpp"

namespace impactkit::cli {
namespace {

struct CheckOptions {
  SystemSource source;
  proofs_checks::CheckSuiteOptions suite;
  std::string only;
  std::string out;
  bool quiet = false;
};

int runCheck(CheckOptions& o) {
  const auto system = o.source.load();
  if (!(o.suite.t_end > 0) || !std::isfinite(o.suite.t_end))
    throw BadInput("--t-end: must be a positive number");
  if (o.suite.samples < 1) throw BadInput("--samples: must be >= 1");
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
  {
    Progress progress("check", "checks", o.quiet);
    o.suite.on_progress = progress.sink();
    results = proofs_checks::runCheckSuite(system, o.suite);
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

Runner addCheckCommand(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "check", "Check every claim of the paper numerically on one system (report.md, report.json)");
  auto o = std::make_shared<CheckOptions>();
  o->source.addOptions(*cmd);
  cmd->add_option("--t-end", o->suite.t_end,
                  "Horizon of the master, observer and Theorem 1 runs [s]")
      ->capture_default_str();
  cmd->add_option("--samples", o->suite.samples,
                  "Sampled impacts and pairs for the impact-law checks")
      ->capture_default_str();
  cmd->add_option("--seed", o->suite.seed, "Seed of every random draw")->capture_default_str();
  cmd->add_option("--only", o->only, "Run only these checks (comma-separated names)");
  cmd->add_option("--out", o->out, "Output directory (report.md, report.json, pictures)")
      ->required();
  cmd->add_flag("--quiet", o->quiet, "No progress on stderr");
  return [o] { return runCheck(*o); };
}

}  // namespace impactkit::cli
