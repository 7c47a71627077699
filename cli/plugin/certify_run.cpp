// impactkit certify, the run (in the plugin impactkit-certify.so, cli/proofs_plugin.hpp): is
// the impact law maximal monotone (Section 5, Proposition 1)? Exact certificate, sampled checks,
// optional Ipopt margin and restitution sweep; report.md and report.json in --out DIR, one
// verdict line on stdout. Exit 0 whatever the verdict.

#include <fmt/format.h>

#include <filesystem>
#include <iostream>
#include <optional>

#include "cli_support.hpp"
#include "impactkit/analysis/atomic_file.hpp"
#include "impactkit/proofs_checks/certification.hpp"
#include "impactkit/proofs_checks/certification_report.hpp"
#include "impactkit/proofs_checks/restitution_sweep.hpp"
#include "impactkit/proofs_checks/robustness_margin.hpp"
#include "progress.hpp"
#include "proofs_plugin.hpp"

namespace impactkit::cli {
namespace {

namespace pc = proofs_checks;

/// The largest --sweep-resolution: its square of exact certificates (docs/certification.md).
constexpr int kMaxSweepResolution = 501;
/// The verdict is L_S <= 1 + tol; beyond 1e-6 the tolerance exceeds the pieces' round-off by
/// nine orders of magnitude and flips verdicts (docs/certification.md).
constexpr double kMaxMonotonicityTolerance = 1e-6;
/// Pieces whose inscribed radius (unit box) is at most tol are lower-dimensional.
constexpr double kMaxFullDimensionTolerance = 1e-3;

int runCertify(const CertifyOptions& o) {
  const auto system = o.source.load();
  const int m = system.contacts();
  const laws::ImpactLaw law = impactLawWithOverrides(system, o.law, o.restitution);
  const pc::CertificationDomain domain =
      pc::certificationDomainFromString(o.domain, "certification.domain");
  std::vector<laws::ContactSet> sets{laws::ContactSet::all(m)};
  if (o.all_subsets) {
    sets = pc::CertificationProblem::allNonemptySubsets(m);
  } else if (!o.closed.empty()) {
    laws::ContactSet J(parseIndexList(o.closed, "--closed"));
    if (J.empty()) throw BadInput("--closed: empty set");
    if (J.requiredContacts() > m) {
      throw BadInput("--closed: contact " + std::to_string(J.requiredContacts() - 1) +
                     " does not exist (" + contactRange(m) + ")");
    }
    sets = {J};
  }
  if (o.samples < 1) throw BadInput("--samples: must be >= 1");
  if (o.sweep && m != 2) {
    throw BadInput("--sweep: needs exactly 2 contacts, the system has " + std::to_string(m));
  }
  if (o.sweep_resolution < 2 || o.sweep_resolution > kMaxSweepResolution) {
    throw BadInput(fmt::format("--sweep-resolution: {} (must be in [2, {}])", o.sweep_resolution,
                               kMaxSweepResolution));
  }
  if (o.margin_starts < 1) throw BadInput("--margin-starts: must be >= 1");
  if (!(o.monotonicity_tolerance >= 0.0 && o.monotonicity_tolerance <= kMaxMonotonicityTolerance)) {
    throw BadInput(fmt::format(
        "--monotonicity-tolerance: {:g} (must be in [0, {:g}]: the piece norms carry round-off "
        "~1e-15, a larger tolerance calls laws with L_S above 1 monotone)",
        o.monotonicity_tolerance, kMaxMonotonicityTolerance));
  }
  if (!(o.full_dimension_tolerance > 0.0 &&
        o.full_dimension_tolerance <= kMaxFullDimensionTolerance)) {
    throw BadInput(fmt::format(
        "--full-dimension-tolerance: {:g} (must be in (0, {:g}]: a larger inscribed radius drops "
        "full-dimensional pieces from the certificate)",
        o.full_dimension_tolerance, kMaxFullDimensionTolerance));
  }
  checkOutOption(o.out);
  const std::filesystem::path dir(o.out);
  // The run owns its directory: no report or sweep of an earlier run stays (core::IoError, exit
  // 4, when it cannot be created or cleared).
  analysis::prepareOutputDirectory(dir, pc::certificationFiles());

  const pc::CertificationProblem problem(system.M(), system.W(), law, domain, sets);
  pc::CertificationOptions copt;
  copt.exact.monotonicity_tolerance = o.monotonicity_tolerance;
  copt.exact.region.full_dimension_tolerance = o.full_dimension_tolerance;
  copt.sampled.samples = o.samples;
  copt.sampled.seed = o.seed;
  setPhase("certifying");
  const pc::Certification cert = pc::certify(problem, copt);

  std::optional<pc::RobustnessMargin> margin;
  if (o.margin) {
    pc::MarginOptions mopt;
    mopt.starts = o.margin_starts;
    mopt.seed = o.seed;
    mopt.exact = copt.exact;
    margin = pc::robustnessMargin(problem, mopt);
  }
  std::optional<pc::RestitutionSweep> sweep;
  if (o.sweep) {
    pc::SweepOptions sopt;
    sopt.resolution = o.sweep_resolution;
    sopt.exact = copt.exact;
    setPhase(fmt::format("sweeping the restitution square ({0} x {0} points)", o.sweep_resolution));
    Progress progress("certify --sweep", "columns", o.quiet);
    sopt.on_progress = progress.sink();
    sweep = pc::sweepRestitution(problem, sopt);
  }
  pc::CertificationReport report;
  report.system_name = system.name();
  report.problem = &problem;
  report.certification = &cert;
  report.margin = margin ? &*margin : nullptr;
  report.sweep = sweep ? &*sweep : nullptr;
  pc::writeCertificationReport(dir, report);
  if (sweep) {
    // The picture after the report: a gnuplot failure (one line) leaves every data file written.
    pc::writeSweepFiles(
        dir, *sweep,
        fmt::format("{}: {} law, {} domain, coupling {:.3g}", system.name(),
                    laws::toString(law.kind), pc::toString(domain), problem.normalisedCoupling()));
  }
  std::cout << fmt::format("{} L_S={:.12g} L_Z={:.12g} agree={}", pc::verdictString(cert),
                           cert.exact.L_S, cert.exact.L_Z, cert.agree ? "yes" : "NO")
            << std::endl;
  return kOk;
}

}  // namespace
}  // namespace impactkit::cli

extern "C" __attribute__((visibility("default"))) int impactkit_run_certify(
    const impactkit::cli::CertifyOptions& o) {
  return impactkit::cli::runCertify(o);
}
