/// \file
/// \brief impactkit.check from Python (docs/python.md): every claim of the paper checked
/// numerically on one system (the energy identity eq. 15, Proposition 1's maps, Proposition 2's
/// bounds, Corollary 1, Theorem 1), with the checks library linked directly (the CLI loads it
/// from its plugin), its options checked by the CLI's function (checkCheckSuiteOptions).

#include <fmt/format.h>

#include <nlohmann/json.hpp>

#include <pybind11/eigen.h>

#include <cmath>
#include <string>
#include <vector>

#include "arrays.hpp"
#include "impactkit/analysis/atomic_file.hpp"
#include "impactkit/proofs_checks/certification_report.hpp"
#include "impactkit/proofs_checks/certify_study.hpp"
#include "impactkit/proofs_checks/check_suite.hpp"
#include "interruptible.hpp"
#include "json_to_python.hpp"
#include "studies.hpp"

namespace impactkit::python {

namespace {

/// A list of names: "a,b" (the CLI's text) or a sequence of strings.
std::vector<std::string> nameList(KeywordOptions& o, const std::string& name) {
  std::vector<std::string> out;
  const py::object v = o.raw(name);
  if (v.is_none()) return out;
  if (py::isinstance<py::str>(v)) {
    const std::string text = v.cast<std::string>();
    for (std::size_t start = 0; start <= text.size();) {
      const std::size_t comma = text.find(',', start);
      out.push_back(text.substr(start, comma == std::string::npos ? comma : comma - start));
      if (comma == std::string::npos) break;
      start = comma + 1;
    }
    return out;
  }
  if (!py::isinstance<py::list>(v) && !py::isinstance<py::tuple>(v))
    throw KeywordError(name, "expected 'a,b' or a list of names");
  for (auto item : v) {
    if (!py::isinstance<py::str>(item)) throw KeywordError(name, "expected a list of names");
    out.push_back(item.cast<std::string>());
  }
  return out;
}

py::object certify(py::handle system_obj, const py::kwargs& kwargs) {
  const SystemHandle& h = systemArg(system_obj);
  return withKeywords("certify", [&] {
    KeywordOptions o("certify", kwargs);
    const auto system = h.system;
    proofs_checks::CertifyRequest rq;
    if (o.has("law")) rq.law = o.text("law", "");
    if (o.has("restitution"))
      rq.restitution = vectorArg(o.raw("restitution"), "restitution", system->contacts());
    rq.domain = o.text("domain", rq.domain);
    if (o.has("closed")) {
      const Eigen::VectorXd c = vectorArg(o.raw("closed"), "closed");
      std::vector<int> indices;
      for (Eigen::Index i = 0; i < c.size(); ++i) {
        if (c(i) != std::floor(c(i)) || std::abs(c(i)) > 1e9)
          throw KeywordError("closed", fmt::format("{:g} is not a contact index", c(i)));
        indices.push_back(static_cast<int>(c(i)));
      }
      rq.closed = indices;
    }
    rq.all_subsets = o.flag("all_subsets", rq.all_subsets);
    rq.samples = o.integer("samples", rq.samples);
    rq.seed = seedKeyword(o, "seed", rq.seed);
    rq.margin = o.flag("margin", rq.margin);
    rq.margin_starts = o.integer("margin_starts", rq.margin_starts);
    rq.sweep = o.flag("sweep", rq.sweep);
    rq.sweep_resolution = o.integer("sweep_resolution", rq.sweep_resolution);
    rq.monotonicity_tolerance = o.number("monotonicity_tolerance", rq.monotonicity_tolerance);
    rq.full_dimension_tolerance = o.number("full_dimension_tolerance", rq.full_dimension_tolerance);
    const std::string out = outKeyword(o);
    const py::object progress = progressKeyword(o);
    o.finish();
    const StudyDirectory dir(out);
    const proofs_checks::CertifySystem cs{system->M(), system->W(), system->impactLaw(),
                                          system->name()};
    // Ctrl-C: the study stops at its next sample, margin start or sweep column, writing no
    // report, and KeyboardInterrupt is raised.
    const proofs_checks::CertifyOutcome outcome = runInterruptibly(
        [&](const std::atomic<bool>& stop, ProgressReport report) {
          proofs_checks::CertifyRequest request = rq;
          request.stop = &stop;
          request.on_sweep_progress = report.sink();
          return proofs_checks::runCertifyStudy(cs, request, dir.path());
        },
        progress);
    const auto& cert = outcome.certification;
    py::object r = studyResult(dir, readJsonFile(dir.path() / "report.json"));
    r.attr("verdict") = proofs_checks::verdictString(cert);
    r.attr("monotone") = proofs_checks::verdictString(cert) == "monotone";
    r.attr("L_S") = cert.exact.L_S;
    r.attr("L_Z") = cert.exact.L_Z;
    r.attr("agree") = cert.agree;
    r.attr("verdict_line") = outcome.verdict_line;
    if (outcome.sweep) {
      const Eigen::MatrixXd L_S = outcome.sweep->L_S;
      r.attr("sweep_L_S") = py::cast(L_S);  // rows: eps2, columns: eps1, both 0..1
    } else {
      r.attr("sweep_L_S") = py::none();
    }
    return r;
  });
}

py::object check(py::handle system_obj, const py::kwargs& kwargs) {
  const SystemHandle& h = systemArg(system_obj);
  return withKeywords("check", [&] {
    KeywordOptions o("check", kwargs);
    proofs_checks::CheckSuiteOptions suite;
    suite.t_end = o.number("t_end", suite.t_end);
    suite.samples = o.integer("samples", suite.samples);
    suite.seed = seedKeyword(o, "seed", suite.seed);
    suite.only = nameList(o, "only");
    const std::string out = outKeyword(o);
    const bool force = o.flag("force", false);
    const py::object progress = progressKeyword(o);
    o.finish();
    const auto system = h.system;
    proofs_checks::checkCheckSuiteOptions(*system, suite, force);
    const StudyDirectory dir(out);
    suite.out = dir.path();
    // Ctrl-C: the suite stops before its next check (or at the observer run's next sample),
    // writing no report, and KeyboardInterrupt is raised.
    const std::vector<proofs_checks::CheckResult> results = runInterruptibly(
        [&](const std::atomic<bool>& stop, ProgressReport report) {
          proofs_checks::CheckSuiteOptions options = suite;
          options.stop = &stop;
          options.on_progress = report.sink();
          analysis::prepareOutputDirectory(options.out, proofs_checks::checkSuiteFiles());
          auto r = proofs_checks::runCheckSuite(*system, options);
          proofs_checks::writeCheckReport(*system, options, r);
          return r;
        },
        progress);
    py::object r = studyResult(dir, readJsonFile(dir.path() / "report.json"));
    py::dict statuses;
    bool passed = true;
    for (const auto& c : results) {
      statuses[py::str(c.name)] = proofs_checks::toString(c.status);
      passed = passed && c.status != proofs_checks::CheckStatus::Fail;
    }
    r.attr("checks") = statuses;
    r.attr("passed") = passed;
    return r;
  });
}

}  // namespace

void bindProofStudies(py::module_& m) {
  static const std::string certify_doc = [] {
    const proofs_checks::CertifyRequest d;
    return fmt::format(
        R"doc(certify(system, *, law=None, restitution=None, domain='switched', closed=None, ...) -> StudyResult

Is the impact law maximal monotone (Definition 3, Section 5, Proposition 1)? The exact
certificate (L_S, L_Z), the sampled checks, optionally the Ipopt robustness margin and the
(eps1, eps2) sweep: `impactkit certify`. A verdict of NOT monotone is a result, not an error.

Returns a StudyResult: summary (report.json's dict), verdict ('monotone' | 'not_monotone'),
monotone, L_S, L_Z, agree (exact and sampled verdicts agree), verdict_line (the CLI's stdout
line), sweep_L_S (the sweep's L_S grid, rows eps2, columns eps1 in [0, 1]; or None), out.

Options (keywords; the CLI's flags in snake_case, the same defaults and checks):
law=None: 'newton' | 'poisson' (default: the system's); restitution=None: m numbers in [0, 1].
domain='{}': 'switched' (all of R^m, eq. 23) | 'geometric' (gamma- <= 0).
closed=None: the closed contacts (indices from 0; default all); all_subsets=False: every
  nonempty closed set (excludes closed).
samples={}: random pairs of the sampled checks; seed={}: their seed (and the margin's starts).
margin=False: the Ipopt robustness margin; margin_starts={}: starts per piece.
sweep=False: the (eps1, eps2) square (two contacts only); sweep_resolution={}: in [2, {}].
monotonicity_tolerance={:g}: monotone iff L_S <= 1 + tol, in [0, {:g}].
full_dimension_tolerance={:g}: a piece is full-dimensional iff its inscribed radius exceeds it,
  in (0, {:g}].
out=None: report.md, report.json (and sweep.*); None: a temporary directory, removed.
progress=None: a callable progress(done, total) in sweep columns. The GIL is released; Ctrl-C
  stops the study at its next sampled pair, margin start or sweep column and raises
  KeyboardInterrupt (no report is written).
Unknown options raise impactkit.InputError naming them.)doc",
        d.domain, d.samples, d.seed, d.margin_starts, d.sweep_resolution,
        proofs_checks::kMaxSweepResolution, d.monotonicity_tolerance,
        proofs_checks::kMaxMonotonicityTolerance, d.full_dimension_tolerance,
        proofs_checks::kMaxFullDimensionTolerance);
  }();
  m.def("certify", &certify, py::arg("system"), certify_doc.c_str());
  static const std::string check_doc = [] {
    const proofs_checks::CheckSuiteOptions d;
    return fmt::format(
        R"doc(check(system, *, t_end={:g}, samples={}, seed={}, only=None, out=None, force=False) -> StudyResult

Every claim of the paper checked numerically on one system, pass or fail: `impactkit check`.

Returns a StudyResult: summary (report.json's dict), checks ({{name: 'pass' | 'fail' |
'not_applicable'}}), passed (no check failed: the CLI's exit code 0 rather than 1), out.

Options (keywords; the CLI's flags in snake_case, the same defaults and checks):
t_end={:g}: the horizon of the master, observer and Theorem 1 runs [s] (finite, > 0).
samples={}: sampled impacts and pairs for the impact-law checks (>= 1).
seed={}: the seed of every random draw.
only=None: run only these checks ('a,b' or a list of names).
out=None: report.md, report.json and the observer/ run; None: a temporary directory, removed.
force=False: run although the observer run exceeds the limits of docs/simulation.md.
progress=None: a callable progress(done, total) in checks. The GIL is released; Ctrl-C stops
  the suite before its next check (or at the observer run's next sample) and raises
  KeyboardInterrupt (no report is written).
Unknown options raise impactkit.InputError naming them.)doc",
        d.t_end, d.samples, d.seed, d.t_end, d.samples, d.seed);
  }();
  m.def("check", &check, py::arg("system"), check_doc.c_str());
}

}  // namespace impactkit::python
