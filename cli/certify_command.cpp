// impactkit certify: is the impact law maximal monotone (Section 5, Proposition 1)? Exact
// certificate, sampled checks, optional Ipopt margin and restitution sweep; report.md and
// report.json in --out DIR, one verdict line on stdout. Exit 0 whatever the verdict.

#include <fmt/format.h>

#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>

#include "cli_support.hpp"
#include "commands.hpp"
#include "impactkit/analysis/atomic_file.hpp"
#include "impactkit/proofs_checks/certification.hpp"
#include "impactkit/proofs_checks/certification_report.hpp"
#include "impactkit/proofs_checks/restitution_sweep.hpp"
#include "impactkit/proofs_checks/robustness_margin.hpp"
#include "progress.hpp"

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

struct CertifyOptions {
  SystemSource source;
  std::string law;
  std::string restitution;
  std::string domain = "switched";
  std::string closed;
  bool all_subsets = false;
  int samples = 100000;
  std::uint64_t seed = 1;
  bool margin = false;
  bool sweep = false;
  bool quiet = false;
  int sweep_resolution = 101;
  int margin_starts = 4;
  double monotonicity_tolerance = 1e-9;
  double full_dimension_tolerance = 1e-9;
  std::string out;
};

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

Runner addCertifyCommand(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "certify", "Certify maximal monotonicity of the impact law (Section 5, Proposition 1)");
  auto o = std::make_shared<CertifyOptions>();
  o->source.addOptions(*cmd);
  cmd->add_option("--law", o->law, "Impact law: newton | poisson (default: the system's)");
  cmd->add_option("--restitution", o->restitution,
                  "Restitution coefficients e1,e2,... in [0, 1] (default: the system's)");
  cmd->add_option("--domain", o->domain,
                  "Pre-impact velocities: switched (all of R^m, eq. 23) | geometric (gamma- <= 0)")
      ->capture_default_str();
  auto* closed = cmd->add_option("--closed", o->closed, "Closed contacts i,j,... (default: all)");
  auto* all = cmd->add_flag("--all-subsets", o->all_subsets, "Certify every nonempty closed set");
  closed->excludes(all);
  all->excludes(closed);
  cmd->add_option("--samples", o->samples, "Random pairs for the sampled checks")
      ->capture_default_str();
  cmd->add_option("--seed", o->seed, "Seed of the random pairs (and margin starts)")
      ->capture_default_str();
  cmd->add_flag("--margin", o->margin, "Compute the Ipopt robustness margin of the restitution");
  cmd->add_option("--margin-starts", o->margin_starts, "Ipopt starts per piece for --margin")
      ->capture_default_str();
  cmd->add_flag("--sweep", o->sweep, "Sweep the (eps1, eps2) square (two contacts only)");
  cmd->add_option("--sweep-resolution", o->sweep_resolution,
                  "Grid points per axis of --sweep, in [2, 501]")
      ->capture_default_str();
  cmd->add_flag("--quiet", o->quiet, "No progress on stderr (--sweep)");
  cmd->add_option("--monotonicity-tolerance", o->monotonicity_tolerance,
                  "Monotone iff L_S <= 1 + tol, tol in [0, 1e-6]")
      ->capture_default_str();
  cmd->add_option("--full-dimension-tolerance", o->full_dimension_tolerance,
                  "A piece is full-dimensional iff its inscribed radius (unit box) exceeds tol, in "
                  "(0, 1e-3]")
      ->capture_default_str();
  cmd->add_option("--out", o->out, "Output directory (report.md, report.json, sweep.*)")
      ->required();
  return [o] { return runCertify(*o); };
}

}  // namespace impactkit::cli
