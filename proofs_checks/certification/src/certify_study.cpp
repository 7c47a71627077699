#include "impactkit/proofs_checks/certify_study.hpp"

#include <fmt/format.h>

#include <stdexcept>

#include "impactkit/analysis/atomic_file.hpp"
#include "impactkit/laws/errors.hpp"
#include "impactkit/proofs_checks/certification_report.hpp"
#include "impactkit/proofs_checks/restitution_sweep.hpp"
#include "impactkit/proofs_checks/robustness_margin.hpp"

namespace impactkit::proofs_checks {

namespace {

std::string contactRange(int m) {
  if (m <= 0) return "the system has no contacts";
  return "contacts are 0.." + std::to_string(m - 1);
}

}  // namespace

CertifyOutcome runCertifyStudy(const CertifySystem& system, const CertifyRequest& rq,
                               const std::filesystem::path& dir) {
  const auto phase = [&](const std::string& p) {
    if (rq.on_phase) rq.on_phase(p);
  };
  const int m = static_cast<int>(system.W.cols());
  CertifyOutcome outcome;
  laws::ImpactLaw& law = outcome.law;
  law = system.law;
  if (rq.law) law.kind = laws::impactLawKindFromString(*rq.law, "impact_law.kind");
  if (rq.restitution) law.restitution = *rq.restitution;
  try {
    laws::validateImpactLaw(law, m);
  } catch (const std::invalid_argument& e) {
    throw laws::InputError("certification.restitution", e.what());
  }
  const CertificationDomain domain =
      certificationDomainFromString(rq.domain, "certification.domain");
  if (rq.all_subsets && rq.closed)
    throw laws::InputError("certification.closed, certification.all_subsets", "exclude each other");
  std::vector<laws::ContactSet> sets{laws::ContactSet::all(m)};
  if (rq.all_subsets) {
    sets = CertificationProblem::allNonemptySubsets(m);
  } else if (rq.closed) {
    for (const int i : *rq.closed)
      if (i < 0)
        throw laws::InputError(
            "certification.closed",
            fmt::format("'{}' is not a contact index (expected i,j,... from 0)", i));
    laws::ContactSet J(*rq.closed);
    if (J.empty()) throw laws::InputError("certification.closed", "empty set");
    if (J.requiredContacts() > m)
      throw laws::InputError("certification.closed",
                             "contact " + std::to_string(J.requiredContacts() - 1) +
                                 " does not exist (" + contactRange(m) + ")");
    sets = {J};
  }
  if (rq.samples < 1) throw laws::InputError("certification.samples", "must be >= 1");
  if (rq.sweep && m != 2)
    throw laws::InputError("certification.sweep",
                           "needs exactly 2 contacts, the system has " + std::to_string(m));
  if (rq.sweep_resolution < 2 || rq.sweep_resolution > kMaxSweepResolution)
    throw laws::InputError(
        "certification.sweep_resolution",
        fmt::format("{} (must be in [2, {}])", rq.sweep_resolution, kMaxSweepResolution));
  if (rq.margin_starts < 1) throw laws::InputError("certification.margin_starts", "must be >= 1");
  if (!(rq.monotonicity_tolerance >= 0.0 && rq.monotonicity_tolerance <= kMaxMonotonicityTolerance))
    throw laws::InputError(
        "certification.monotonicity_tolerance",
        fmt::format("{:g} (must be in [0, {:g}]: the piece norms carry round-off ~1e-15, a larger "
                    "tolerance calls laws with L_S above 1 monotone)",
                    rq.monotonicity_tolerance, kMaxMonotonicityTolerance));
  if (!(rq.full_dimension_tolerance > 0.0 &&
        rq.full_dimension_tolerance <= kMaxFullDimensionTolerance))
    throw laws::InputError(
        "certification.full_dimension_tolerance",
        fmt::format("{:g} (must be in (0, {:g}]: a larger inscribed radius drops full-dimensional "
                    "pieces from the certificate)",
                    rq.full_dimension_tolerance, kMaxFullDimensionTolerance));
  // The run owns its directory: no report or sweep of an earlier run stays (core::IoError when
  // it cannot be created or cleared).
  analysis::prepareOutputDirectory(dir, certificationFiles());

  const CertificationProblem problem(system.M, system.W, law, domain, sets);
  CertificationOptions copt;
  copt.exact.monotonicity_tolerance = rq.monotonicity_tolerance;
  copt.exact.region.full_dimension_tolerance = rq.full_dimension_tolerance;
  copt.sampled.samples = rq.samples;
  copt.sampled.seed = rq.seed;
  copt.sampled.stop = rq.stop;
  phase("certifying");
  outcome.certification = certify(problem, copt);
  const Certification& cert = outcome.certification;

  std::optional<RobustnessMargin> margin;
  if (rq.margin) {
    MarginOptions mopt;
    mopt.starts = rq.margin_starts;
    mopt.seed = rq.seed;
    mopt.exact = copt.exact;
    mopt.stop = rq.stop;
    margin = robustnessMargin(problem, mopt);
  }
  std::optional<RestitutionSweep>& sweep = outcome.sweep;
  if (rq.sweep) {
    SweepOptions sopt;
    sopt.resolution = rq.sweep_resolution;
    sopt.exact = copt.exact;
    phase(fmt::format("sweeping the restitution square ({0} x {0} points)", rq.sweep_resolution));
    sopt.on_progress = rq.on_sweep_progress;
    sopt.stop = rq.stop;
    sweep = sweepRestitution(problem, sopt);
  }
  throwIfStopped(rq.stop, "certify");  // a stop during the last phase: still no report
  CertificationReport report;
  report.system_name = system.name;
  report.problem = &problem;
  report.certification = &cert;
  report.margin = margin ? &*margin : nullptr;
  report.sweep = sweep ? &*sweep : nullptr;
  writeCertificationReport(dir, report);
  if (sweep) {
    // The picture after the report: a gnuplot failure leaves every data file written.
    writeSweepFiles(
        dir, *sweep,
        fmt::format("{}: {} law, {} domain, coupling {:.3g}", system.name, laws::toString(law.kind),
                    toString(domain), problem.normalisedCoupling()));
  }
  outcome.verdict_line = fmt::format("{} L_S={:.12g} L_Z={:.12g} agree={}", verdictString(cert),
                                     cert.exact.L_S, cert.exact.L_Z, cert.agree ? "yes" : "NO");
  return outcome;
}

}  // namespace impactkit::proofs_checks
