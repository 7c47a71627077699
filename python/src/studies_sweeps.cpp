/// \file
/// \brief The sweeping studies of impactkit from Python (docs/python.md): the brute-force
/// bifurcation diagram and the basins of attraction of the stroboscopic map P(x) (docs/
/// periodic.md), and the observer's noise-level study (V of eq. 47 under noisy collision times,
/// docs/robustness.md). Each runs the library function the CLI runs, in a study directory (the
/// user's out, or a temporary one), without the GIL and interruptibly (interruptible.hpp); the
/// options the CLI assembles in cli/ are assembled here in the CLI's order.

#include <fmt/format.h>

#include <nlohmann/json.hpp>

#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include <pybind11/stl.h>

#include "arrays.hpp"
#include "impactkit/analysis/basins.hpp"
#include "impactkit/analysis/bifurcation_diagram.hpp"
#include "impactkit/analysis/robustness_study.hpp"
#include "impactkit/analysis/run_estimate.hpp"
#include "impactkit/analysis/run_setup.hpp"
#include "impactkit/analysis/system_parameter.hpp"
#include "impactkit/core/engine/slave_simulation.hpp"
#include "impactkit/core/integrators/integrator_options.hpp"
#include "interruptible.hpp"
#include "json_to_python.hpp"
#include "run_keywords.hpp"
#include "studies.hpp"

namespace impactkit::python {
namespace {

namespace fs = std::filesystem;

/// The progress sink of a study's options forwarding to runInterruptibly's report.
std::function<void(std::size_t, std::size_t)> progressSink(const ProgressReport& report) {
  return [report](std::size_t done, std::size_t total) {
    report(static_cast<double>(done), static_cast<double>(total));
  };
}

/// The integrator of bifurcation and basins: 'exact' (default) or 'cvode' (the CLI refuses
/// 'timestep': the sections need located impacts).
core::IntegratorKind sectionIntegrator(const std::string& name) {
  const core::IntegratorKind kind = core::integratorKindFromString(name, "integrator.kind");
  if (kind == core::IntegratorKind::TimeStep)
    throw KeywordError("integrator",
                       "timestep is not offered (the impact section needs located impacts): "
                       "exact or cvode");
  return kind;
}

/// A pair a,b of the CLI (--x-range): a sequence of two numbers.
std::pair<double, double> rangeKeyword(KeywordOptions& o, const std::string& name,
                                       std::pair<double, double> fallback) {
  if (!o.has(name)) return fallback;
  const Eigen::VectorXd v = vectorArg(o.raw(name), name, 2);
  return {v(0), v(1)};
}

py::object outOrNone(const StudyDirectory& dir, const std::string& out) {
  return dir.temporary() ? py::object(py::none()) : py::object(py::str(out));
}

py::object bifurcation(py::handle system_obj, const py::kwargs& kwargs) {
  const SystemHandle& h = systemArg(system_obj);
  return withKeywords("bifurcation", [&] {
    KeywordOptions o("bifurcation", kwargs);
    analysis::BifurcationOptions b;
    if (!o.has("parameter")) throw KeywordError("parameter", "required (omega, amplitude, ...)");
    b.parameter = o.text("parameter", "");
    // `from` is a Python keyword: from_ (and to, for symmetry with the CLI's --to).
    for (const char* name : {"from_", "to"})
      if (!o.has(name)) throw KeywordError(name, "required (the parameter's range)");
    b.from = o.number("from_", 0.0);
    b.to = o.number("to", 0.0);
    if (!std::isfinite(b.from)) throw KeywordError("from_", "the range must be finite");
    if (!o.has("values")) throw KeywordError("values", "required (the number of values)");
    b.values = o.integer("values", 0);
    b.transient_periods = o.integer("transient_periods", b.transient_periods);
    b.sample_periods = o.integer("sample_periods", b.sample_periods);
    const std::string section = o.text("section", "strobe");
    const std::string direction = o.text("direction", "up");
    b.blocks = o.integer("blocks", b.blocks);
    b.coordinate = o.text("coordinate", b.coordinate);
    b.threads = o.integer("threads", b.threads);
    b.distinct_tolerance = o.number("distinct_tol", b.distinct_tolerance);
    b.overlay = o.text("overlay", "");
    b.resume = o.flag("resume", false);
    const std::string out = outKeyword(o);
    const bool figure = !o.flag("no_figure", false);
    const py::object progress = progressKeyword(o);
    const std::string integrator = o.text("integrator", "exact");
    o.finish();
    // The CLI's order (cli/bifurcation_command.cpp): section, direction, integrator, then
    // runBifurcationDiagram's own checks.
    b.section = analysis::parseSection(section);
    if (direction == "up" || direction == "down" || direction == "both") {
      b.up = direction != "down";
      b.down = direction != "up";
    } else {
      throw KeywordError("direction", "'" + direction + "' (expected up, down or both)");
    }
    b.simulation.integrator.kind = sectionIntegrator(integrator);
    if (b.resume && out.empty())
      throw KeywordError("resume", "needs out (the directory of the sweep to continue)");
    const StudyDirectory dir(out);
    b.out = dir.path();
    b.figure = figure && !dir.temporary();
    b.command_line = "impactkit.bifurcation(" + h.label + ", ...)";
    const auto system = h.system;
    const analysis::BifurcationOutcome outcome = runInterruptibly(
        [&](const std::atomic<bool>& stop, ProgressReport report) {
          analysis::BifurcationOptions options = b;
          options.stop = &stop;
          options.on_progress = progressSink(report);
          return analysis::runBifurcationDiagram(system->description(), options);
        },
        progress);
    py::object r = py::cast(StudyResult{});
    r.attr("summary") = jsonToPython(readJsonFile(dir.path() / "summary.json"));
    r.attr("samples") = csvArray(dir.path() / "samples.csv");
    r.attr("values_done") = outcome.values_done;
    r.attr("values_failed") = outcome.values_failed;
    r.attr("values_total") = outcome.values_total;
    r.attr("complete") = outcome.complete;
    r.attr("out") = outOrNone(dir, out);
    return r;
  });
}

}  // namespace

void bindSweepStudies(py::module_& m) {
  static const std::string bifurcation_doc = [] {
    const analysis::BifurcationOptions d;
    return fmt::format(
        R"doc(bifurcation(system, *, parameter, from_, to, values, out=None, ...) -> StudyResult

The brute-force bifurcation diagram: the parameter swept over `values` evenly spaced values,
each run starting from the state the previous one ended in, its section points recorded after a
transient: `impactkit bifurcation` (docs/periodic.md). The GIL is released; Ctrl-C raises
KeyboardInterrupt and leaves, with out, a sweep that resume=True continues.

Returns a StudyResult: summary (summary.json), samples (samples.csv as a structured array),
values_done, values_failed, values_total, complete, out.

Options (keywords; the CLI's flags in snake_case, the same defaults and checks):
parameter: omega, amplitude, restitution, restitution[i], gap[i], damping (required).
from_, to: the first and last values (required; from_ is the CLI's --from).
values: the number of values (required, >= 1).
transient_periods={}: forcing periods run at each value before sampling.
sample_periods={}: forcing periods sampled at each value after the transient.
section='strobe': 'strobe' (t = 0 mod T) | 'impact[i]' (the impacts of contact i).
direction='up': 'up' | 'down' | 'both'.
blocks={}: chains per direction, each from the initial state (part of the study).
coordinate=None: the figure's vertical axis: q<i>, u<i>, phase, gamma.
threads={}: worker threads (chains in parallel): 0 = one per hardware thread.
integrator='exact': 'exact' | 'cvode'.
distinct_tol={:g}: section points of one value closer than this (relative) count as one.
overlay=None: a branches.csv of impactkit continue, drawn over the samples.
out=None: the study's directory (None: a temporary one, removed); resume=False: continue it.
no_figure=False: with out, do not run gnuplot.
progress=None: a callable progress(done, total) in values.
Unknown options raise impactkit.InputError naming them.)doc",
        d.transient_periods, d.sample_periods, d.blocks, d.threads, d.distinct_tolerance);
  }();
  m.def("bifurcation", &bifurcation, py::arg("system"), bifurcation_doc.c_str());
}

}  // namespace impactkit::python
