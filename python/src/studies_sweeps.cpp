/// \file
/// \brief The sweeping studies of impactkit from Python (docs/python.md): the brute-force
/// bifurcation diagram and the basins of attraction of the stroboscopic map P(x) (docs/
/// periodic.md), and the observer's noise-level study (V of eq. 47 under noisy collision times,
/// docs/robustness.md). Each runs the library function the CLI runs, in a study directory (the
/// user's out, or a temporary one), without the GIL and interruptibly (interruptible.hpp), its
/// options assembled and checked by the CLI's functions (analysis/study_setup.hpp).

#include <fmt/format.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <string>
#include <tuple>
#include <vector>

#include <pybind11/stl.h>

#include "arrays.hpp"
#include "impactkit/analysis/basins.hpp"
#include "impactkit/analysis/bifurcation_diagram.hpp"
#include "impactkit/analysis/robustness_study.hpp"
#include "impactkit/analysis/run_setup.hpp"
#include "impactkit/analysis/study_setup.hpp"
#include "interruptible.hpp"
#include "json_to_python.hpp"
#include "run_keywords.hpp"
#include "studies.hpp"

namespace impactkit::python {
namespace {

namespace fs = std::filesystem;

/// A pair a,b of the CLI (--x-range): a sequence of two numbers.
std::pair<double, double> rangeKeyword(KeywordOptions& o, const std::string& name,
                                       std::pair<double, double> fallback) {
  if (!o.has(name)) return fallback;
  const Eigen::VectorXd v = vectorArg(o.raw(name), name, 2);
  return {v(0), v(1)};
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
    if (!std::isfinite(b.to)) throw KeywordError("to", "the range must be finite");
    if (!o.has("values")) throw KeywordError("values", "required (the number of values)");
    b.values = o.integer("values", 0);
    b.transient_periods = o.integer("transient_periods", b.transient_periods);
    b.sample_periods = o.integer("sample_periods", b.sample_periods);
    analysis::BifurcationSetup setup;
    setup.section = o.text("section", setup.section);
    setup.direction = o.text("direction", setup.direction);
    b.blocks = o.integer("blocks", b.blocks);
    b.coordinate = o.text("coordinate", b.coordinate);
    b.threads = o.integer("threads", b.threads);
    b.distinct_tolerance = o.number("distinct_tol", b.distinct_tolerance);
    b.overlay = o.text("overlay", "");
    b.resume = o.flag("resume", false);
    const std::string out = outKeyword(o);
    const bool figure = !o.flag("no_figure", false);
    const py::object progress = progressKeyword(o);
    setup.integrator = o.text("integrator", setup.integrator);
    o.finish();
    // The CLI's (analysis/study_setup.hpp), then runBifurcationDiagram's own checks.
    analysis::applyBifurcationSetup(setup, b);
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
          options.on_progress = report.sink();
          return analysis::runBifurcationDiagram(system->description(), options);
        },
        progress);
    py::object r = studyResult(dir, readJsonFile(dir.path() / "summary.json"));
    r.attr("samples") = csvArray(dir.path() / "samples.csv");
    r.attr("values_done") = outcome.values_done;
    r.attr("values_failed") = outcome.values_failed;
    r.attr("values_total") = outcome.values_total;
    r.attr("complete") = outcome.complete;
    return r;
  });
}

/// The CLI's --resolution NX,NY: two integers.
std::pair<int, int> resolutionKeyword(KeywordOptions& o, std::pair<int, int> fallback) {
  if (!o.has("resolution")) return fallback;
  const Eigen::VectorXd r = vectorArg(o.raw("resolution"), "resolution", 2);
  if (r(0) != std::floor(r(0)) || r(1) != std::floor(r(1)) || r(0) > 1e7 || r(1) > 1e7)
    throw KeywordError("resolution", "expected (NX, NY) (integers)");
  return {static_cast<int>(r(0)), static_cast<int>(r(1))};
}

py::object basins(py::handle system_obj, const py::kwargs& kwargs) {
  const SystemHandle& h = systemArg(system_obj);
  return withKeywords("basins", [&] {
    KeywordOptions o("basins", kwargs);
    analysis::BasinOptions b;
    b.x_coordinate = o.text("x_coordinate", b.x_coordinate);
    b.y_coordinate = o.text("y_coordinate", b.y_coordinate);
    std::tie(b.x_lo, b.x_hi) = rangeKeyword(o, "x_range", {b.x_lo, b.x_hi});
    std::tie(b.y_lo, b.y_hi) = rangeKeyword(o, "y_range", {b.y_lo, b.y_hi});
    std::tie(b.nx, b.ny) = resolutionKeyword(o, {b.nx, b.ny});
    b.transient_periods = o.integer("transient_periods", b.transient_periods);
    b.max_period = o.integer("max_period", b.max_period);
    b.tolerance = o.number("tolerance", b.tolerance);
    analysis::BasinSetup setup;
    setup.orbits = textList(o, "orbits");
    if (o.has("parameter")) setup.parameter = o.text("parameter", "");
    if (o.has("value")) setup.value = o.number("value", 0.0);
    b.threads = o.integer("threads", b.threads);
    b.resume = o.flag("resume", false);
    const std::string out = outKeyword(o);
    const bool figure = !o.flag("no_figure", false);
    const py::object progress = progressKeyword(o);
    o.finish();
    // The CLI's (analysis/study_setup.hpp): the system at the parameter's value (validated, as
    // the CLI's does), the orbits read on it, then runBasins' own checks.
    const core::SystemDescription system = analysis::basinSystem(setup, h.system->description());
    if (setup.parameter) (void)core::LinearLagrangianSystem(system);
    if (b.resume && out.empty())
      throw KeywordError("resume", "needs out (the directory of the grid to continue)");
    analysis::readBasinOrbits(setup, system, b);
    const StudyDirectory dir(out);
    b.out = dir.path();
    b.figure = figure && !dir.temporary();
    b.command_line = "impactkit.basins(" + h.label + ", ...)";
    const analysis::BasinOutcome outcome = runInterruptibly(
        [&](const std::atomic<bool>& stop, ProgressReport report) {
          analysis::BasinOptions options = b;
          options.stop = &stop;
          options.on_progress = report.sink();
          return analysis::runBasins(system, options);
        },
        progress);
    py::object r = studyResult(dir, readJsonFile(dir.path() / "summary.json"));
    r.attr("cells") = csvArray(dir.path() / "cells.csv");
    r.attr("cells_done") = outcome.cells_done;
    r.attr("cells_total") = outcome.cells_total;
    r.attr("cells_failed") = outcome.cells_failed;
    r.attr("cells_infeasible") = outcome.cells_infeasible;
    r.attr("attractors") = outcome.attractors;
    r.attr("cells_per_attractor") = outcome.cells_per_attractor;
    r.attr("complete") = outcome.complete;
    return r;
  });
}

/// A noise kind's keyword: the CLI's flag in snake_case ("false-rate" -> false_rate).
std::string kindKeyword(std::string kind) {
  std::replace(kind.begin(), kind.end(), '-', '_');
  return kind;
}

/// A summary's list of objects with nested objects flattened one level ("V_floor": {"q50": x}
/// -> "V_floor.q50": x), for jsonColumns.
std::vector<nlohmann::json> flattenedRows(const nlohmann::json& rows) {
  std::vector<nlohmann::json> out;
  for (const auto& row : rows) {
    nlohmann::json flat = nlohmann::json::object();
    for (auto it = row.begin(); it != row.end(); ++it) {
      if (it->is_object())
        for (auto sub = it->begin(); sub != it->end(); ++sub)
          flat[it.key() + "." + sub.key()] = *sub;
      else
        flat[it.key()] = *it;
    }
    out.push_back(std::move(flat));
  }
  return out;
}

py::object robustness(py::handle system_obj, const py::kwargs& kwargs) {
  const SystemHandle& h = systemArg(system_obj);
  return withKeywords("robustness", [&] {
    KeywordOptions o("robustness", kwargs);
    analysis::RobustnessSetup setup;
    setup.integrator_given = o.has("integrator");
    RunKeywords k = runKeywords(o);
    analysis::RobustnessOptions ro;
    for (const auto& kind : analysis::robustnessKinds()) {
      const std::string name = kindKeyword(kind);
      if (!o.has(name)) continue;
      const Eigen::VectorXd v = vectorArg(o.raw(name), name);
      ro.noise.push_back({kind, std::vector<double>(v.data(), v.data() + v.size())});
    }
    if (o.has("gating")) setup.gating = textList(o, "gating");
    gateKeywords(o, ro.gate);
    ro.trials = o.integer("trials", ro.trials);
    ro.seed = seedKeyword(o, "seed", ro.seed);
    ro.threads = o.integer("threads", ro.threads);
    ro.box = boxKeyword(o, "slave_box");
    ro.tail_fraction = o.number("tail", ro.tail_fraction);
    ro.v_sync = o.number("v_sync", ro.v_sync);
    ro.resume = o.flag("resume", false);
    o.finish();
    // The CLI's order (cli/robustness_command.cpp): the run options, the gates, the integrator
    // and the default box, the run limits (analysis/study_setup.hpp), then
    // runRobustnessStudy's own checks. gating: a list, or one string (commas allowed).
    analysis::checkRunOptions(k.t_end, k.names, k.sim);
    if (ro.resume && k.out.empty())
      throw KeywordError("resume", "needs out (the directory of the study to continue)");
    ro.t_end = k.t_end;
    ro.simulation = k.sim;
    const core::SystemDescription& description = h.system->description();
    analysis::applyRobustnessSetup(setup, description, ro);
    analysis::checkRobustnessLimits(*h.system, ro, k.force);
    const StudyDirectory dir(k.out);
    ro.out = dir.path();
    ro.figure = k.figure && !dir.temporary();
    ro.command_line = "impactkit.robustness(" + h.label + ", ...)";
    const analysis::RobustnessOutcome outcome = runInterruptibly(
        [&](const std::atomic<bool>& stop, ProgressReport report) {
          analysis::RobustnessOptions options = ro;
          options.stop = &stop;
          options.on_progress = report.sink();
          return analysis::runRobustnessStudy(description, options);
        },
        k.progress);
    const nlohmann::json summary = readJsonFile(dir.path() / "summary.json");
    py::object r = studyResult(dir, summary);
    r.attr("levels") = jsonColumns(flattenedRows(summary.at("results").at("levels")));
    r.attr("trials") = jsonLinesColumns(dir.path() / "trials.jsonl", {"study", "trial"});
    r.attr("trials_done") = outcome.trials_done;
    r.attr("trials_failed") = outcome.trials_failed;
    r.attr("complete") = outcome.complete;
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

  static const std::string basins_doc = [] {
    const analysis::BasinOptions d;
    return fmt::format(
        R"doc(basins(system, *, x_range=({:g}, {:g}), y_range=({:g}, {:g}), resolution=({}, {}), out=None, ...) -> StudyResult

Basins of attraction: a grid of initial states (two coordinates of the master's initial state
set to the grid's values), each run transient_periods forcing periods and classified by the
periodic attractor of the stroboscopic map it reaches: `impactkit basins` (docs/periodic.md).
The GIL is released; Ctrl-C raises KeyboardInterrupt and leaves, with out, a grid that
resume=True continues.

Returns a StudyResult: summary (summary.json), cells (cells.csv as a structured array, row-major
with the attractor ids), cells_done, cells_total, cells_failed, cells_infeasible, attractors,
cells_per_attractor (by attractor id, then "other" last), complete, out.

Options (keywords; the CLI's flags in snake_case, the same defaults and checks):
x_coordinate='{}', y_coordinate='{}': the axes, q<i> or u<i> (0-based).
x_range, y_range: (a, b) with a < b (the CLI's a,b); resolution: (NX, NY) cells.
transient_periods={}: forcing periods run before a cell is classified.
max_period={}: the longest period (in forcing periods) looked for.
tolerance={:g}: section points closer than this (relative, inf-norm) are the same.
orbits=None: summary.json files (a string or a list) of impactkit periodic (its orbit) or
  impactkit continue (its stable orbits at this system's value): classify by these orbits.
parameter=None, value=None: set this system parameter (omega, amplitude, restitution[i],
  gap[i], damping) to value first (both or neither).
threads={}: worker threads: 0 = one per hardware thread.
out=None: the study's directory (None: a temporary one, removed); resume=False: continue it.
no_figure=False: with out, do not run gnuplot.
progress=None: a callable progress(done, total) in cells.
Unknown options raise impactkit.InputError naming them.)doc",
        d.x_lo, d.x_hi, d.y_lo, d.y_hi, d.nx, d.ny, d.x_coordinate, d.y_coordinate,
        d.transient_periods, d.max_period, d.tolerance, d.threads);
  }();
  m.def("basins", &basins, py::arg("system"), basins_doc.c_str());

  static const std::string robustness_doc = [] {
    const analysis::RobustnessOptions d;
    return fmt::format(
        R"doc(robustness(system, *, t_end, jitter=None, miss=None, ..., out=None, ...) -> StudyResult

The observer under noisy collision times: for each noise kind and level and each gate, a
Monte-Carlo over slave initial states and noise seeds, V of eq. 47 between the master and the
slave replayed from the corrupted log: `impactkit robustness` (docs/robustness.md). The GIL is
released; Ctrl-C raises KeyboardInterrupt and leaves, with out, a study that resume=True
finishes (every finished trial is kept in trials.jsonl).

Returns a StudyResult: summary (summary.json), levels (summary.json's results.levels as
columns {{key: array}}, nested objects flattened: 'V_floor.q50'), trials (trials.jsonl's
columns, by (study, trial)), trials_done, trials_failed, complete, out.

Options (keywords; the CLI's flags in snake_case, the same defaults and checks):
t_end: the horizon of the master and every trial [s] (required).
jitter, miss, false_rate, latency, dead_time, clock, latency_known, swap: the levels of that
  noise kind (a number or a list; each level a sub-study; 0: the noiseless log); at least one.
gating='none,window': the gates, each a sub-study: 'none' | 'window' (a string, commas allowed,
  or a list).
gating_window={:g}, gating_floor={:g}, gating_memory={}, gating_reopen={}, gating_move='off',
  gating_fill='off', gating_sync_v={:g}: the window gate (as for observe()).
trials={}: trials per level and gate (>= 1).
seed={}: trial i's slave state and noise depend only on (seed, i); an integer in [0, 2^64).
threads={}: worker threads: 0 = one per hardware thread, or 1..4 x the hardware threads.
slave_box=None: uniform offsets, one (lo, hi) pair per component of (q0, u0) (default (-1, 1)).
tail={:g}: the V floor is the median of V over the last fraction tail of the run, in (0, 1].
v_sync={:g}: reached: V <= v_sync from some time to the end (> 0).
out=None: the study's directory (None: a temporary one, removed); resume=False: continue it.
integrator, step, scheme, theta, rtol, atol, method, max_step, dt_output, zeno_tolerance,
  max_events_per_second, force, no_figure: as for simulate() (the exact integrator unless
  integrator is given).
progress=None: a callable progress(done, total) in trials.
Unknown options raise impactkit.InputError naming them.)doc",
        d.gate.ratio, d.gate.floor, d.gate.memory, d.gate.reopen_after, d.gate.sync_v, d.trials,
        d.seed, d.threads, d.tail_fraction, d.v_sync);
  }();
  m.def("robustness", &robustness, py::arg("system"), robustness_doc.c_str());
}

}  // namespace impactkit::python
