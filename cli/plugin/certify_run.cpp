// impactkit certify, the run (in the plugin impactkit-certify.so, cli/proofs_plugin.hpp): is
// the impact law maximal monotone (Section 5, Proposition 1)? Exact certificate, sampled checks,
// optional Ipopt margin and restitution sweep; report.md and report.json in --out DIR, one
// verdict line on stdout. Exit 0 whatever the verdict. The study itself, with its checks, is
// proofs_checks::runCertifyStudy (shared with the Python module).

#include <iostream>
#include <optional>

#include "cli_support.hpp"
#include "impactkit/proofs_checks/certify_study.hpp"
#include "impactkit/proofs_checks/study_interrupted.hpp"
#include "interrupt.hpp"
#include "progress.hpp"
#include "proofs_plugin.hpp"

namespace impactkit::cli {
namespace {

namespace pc = proofs_checks;

int runCertify(const CertifyOptions& o) {
  const auto system = o.source.load();
  pc::CertifyRequest rq;
  if (!o.law.empty()) rq.law = o.law;
  if (!o.restitution.empty()) rq.restitution = parseVector(o.restitution, "--restitution");
  rq.domain = o.domain;
  if (!o.closed.empty()) rq.closed = parseIndexList(o.closed, "--closed");
  rq.all_subsets = o.all_subsets;
  rq.samples = o.samples;
  rq.seed = o.seed;
  rq.margin = o.margin;
  rq.margin_starts = o.margin_starts;
  rq.sweep = o.sweep;
  rq.sweep_resolution = o.sweep_resolution;
  rq.monotonicity_tolerance = o.monotonicity_tolerance;
  rq.full_dimension_tolerance = o.full_dimension_tolerance;
  checkOutOption(o.out);
  std::optional<Progress> progress;
  rq.on_phase = [&](const std::string& phase) {
    setPhase(phase);
    if (phase.rfind("sweeping", 0) == 0) progress.emplace("certify --sweep", "columns", o.quiet);
  };
  rq.on_sweep_progress = [&](std::size_t done, std::size_t total) {
    if (progress) progress->update(done, total);
  };
  const pc::CertifySystem cs{system.M(), system.W(), system.impactLaw(), system.name()};
  rq.stop = &installInterruptHandlers();  // polled between samples, margin starts, columns
  pc::CertifyOutcome outcome;
  try {
    outcome = pc::runCertifyStudy(cs, rq, o.out);
  } catch (const pc::StudyInterrupted& e) {
    progress.reset();
    return reportStudyInterrupted(e.what(), o.out);
  }
  progress.reset();
  std::cout << outcome.verdict_line << std::endl;
  return kOk;
}

}  // namespace
}  // namespace impactkit::cli

extern "C" __attribute__((visibility("default"))) int impactkit_run_certify(
    const impactkit::cli::CertifyOptions& o) {
  return impactkit::cli::runCertify(o);
}
