/// \file
/// \brief impactkit.continuation (alias continue_) and impactkit.measure from Python
/// (docs/python.md): the pseudo-arclength continuation of a periodic orbit of the stroboscopic
/// map, P_k(x; p) - x = 0 (docs/periodic.md), and an imperfect sensor's event log chi(t)
/// (docs/robustness.md). Both run the library function the CLI runs
/// (analysis/continuation_study.hpp, analysis/measurement_run.hpp), without the GIL and
/// interruptibly (interruptible.hpp).

#include <fmt/format.h>

#include <nlohmann/json.hpp>

#include <atomic>
#include <string>

#include "arrays.hpp"
#include "impactkit/analysis/continuation_study.hpp"
#include "impactkit/analysis/measurement_run.hpp"
#include "impactkit/analysis/system_parameter.hpp"
#include "interruptible.hpp"
#include "json_to_python.hpp"
#include "run_keywords.hpp"
#include "studies.hpp"

namespace impactkit::python {
namespace {

/// A CSV text with a header (branches.csv, the record) as a numpy structured array, parsed as
/// the tests parse the CLI's files (numpy.genfromtxt, one named field per column).
py::object csvTextArray(const std::string& text) {
  const py::module_ numpy = py::module_::import("numpy");
  const py::object stream = py::module_::import("io").attr("StringIO")(text);
  return numpy.attr("genfromtxt")(stream, py::arg("delimiter") = ",", py::arg("names") = true,
                                  py::arg("dtype") = py::none(), py::arg("encoding") = "utf-8",
                                  py::arg("ndmin") = 1);
}

py::object continuation(py::handle system_obj, const py::kwargs& kwargs) {
  const SystemHandle& h = systemArg(system_obj);
  // The CLI's table names the fields by continue's flags.
  return withKeywords("continue", [&] {
    KeywordOptions o("continuation", kwargs);
    analysis::ContinuationStudyRequest rq;
    analysis::ContinuationOptions& c = rq.continuation;
    // `from` is a Python keyword: from_ (the CLI's --from).
    for (const char* name : {"parameter", "from_", "to"})
      if (!o.has(name)) throw KeywordError(name, "required (the parameter and its range)");
    rq.parameter = o.text("parameter", "");
    c.from = o.number("from_", c.from);
    c.to = o.number("to", c.to);
    c.orbit.map.period_multiple = o.integer("period_multiple", c.orbit.map.period_multiple);
    if (o.has("x0")) rq.guess.x0 = vectorArg(o.raw("x0"), "x0");
    rq.guess.transient_periods = o.integer("transient_periods", rq.guess.transient_periods);
    c.initial_step = o.number("step", c.initial_step);
    c.min_step = o.number("min_step", c.min_step);
    c.max_step = o.number("max_step", c.max_step);
    c.max_points = o.integer("max_points", c.max_points);
    c.corrector_tolerance = o.number("corrector_tol", c.corrector_tolerance);
    c.location_tolerance = o.number("location_tol", c.location_tolerance);
    c.parameter_step = o.number("parameter_step", c.parameter_step);
    c.switch_branches = o.flag("switch_branches", c.switch_branches);
    c.switch_eps = o.number("switch_eps", c.switch_eps);
    c.max_period_multiple = o.integer("max_period_multiple", c.max_period_multiple);
    c.max_branches = o.integer("max_branches", c.max_branches);
    c.orbit.grazing_velocity_tolerance =
        o.number("grazing_velocity_tol", c.orbit.grazing_velocity_tolerance);
    c.orbit.grazing_gap_tolerance = o.number("grazing_gap_tol", c.orbit.grazing_gap_tolerance);
    c.grazing_measure_stop = o.number("grazing_stop", c.grazing_measure_stop);
    c.orbit.samples_per_period = o.integer("samples", c.orbit.samples_per_period);
    const std::string out = outKeyword(o);
    rq.figure = !o.flag("no_figure", false);
    const py::object progress = progressKeyword(o);
    o.finish();
    // The CLI's order: the options (without a system), then the study (the parameter on the
    // system, the guess, the directory, the continuation).
    analysis::prepareContinuationStudy(rq);
    rq.out = out;
    rq.command_line = "impactkit.continuation(" + h.label + ", ...)";
    // Progress in points against an upper bound: max_points per branch, every branch.
    const double total =
        static_cast<double>(c.max_points) * (c.switch_branches ? c.max_branches : 1);
    const auto system = h.system;
    const analysis::ContinuationStudyOutcome outcome = runInterruptibly(
        [&](const std::atomic<bool>& stop, ProgressReport report) {
          analysis::ContinuationStudyRequest request = rq;
          request.stop = &stop;
          request.on_point = [report, total](const analysis::ContinuationPoint&,
                                             std::size_t points) {
            report(static_cast<double>(points), total);
          };
          return analysis::runContinuationStudy(system->description(), request);
        },
        progress);
    const nlohmann::json summary = nlohmann::json::parse(outcome.summary_json);
    py::object r = py::cast(StudyResult{});
    r.attr("summary") = jsonToPython(summary);
    r.attr("branches") = csvTextArray(outcome.branches_csv);
    std::vector<nlohmann::json> special(summary.at("special_points").begin(),
                                        summary.at("special_points").end());
    r.attr("special_points") = jsonColumns(special);
    r.attr("points") = outcome.points;
    r.attr("complete") = !outcome.result.interrupted;
    r.attr("out") = out.empty() ? py::object(py::none()) : py::object(py::str(out));
    return r;
  });
}

py::object measure(py::handle system_obj, const py::kwargs& kwargs) {
  const SystemHandle& h = systemArg(system_obj);
  return withKeywords("measure", [&] {
    KeywordOptions o("measure", kwargs);
    analysis::MeasureRequest rq;
    analysis::MeasurementModel& m = rq.model;
    const py::object events = o.raw("events");
    if (o.has("t_end")) rq.t_end = o.number("t_end", 0.0);
    rq.integrator = o.text("integrator", rq.integrator);
    m.jitter = o.number("jitter", m.jitter);
    rq.jitter_kind = o.text("jitter_kind", rq.jitter_kind);
    m.latency = o.number("latency", m.latency);
    m.clock = o.number("clock", m.clock);
    m.p_miss = o.number("miss", m.p_miss);
    m.dead_time = o.number("dead_time", m.dead_time);
    m.false_rate = o.number("false_rate", m.false_rate);
    m.false_contact = o.integer("false_contact", m.false_contact);
    m.p_swap = o.number("swap", m.p_swap);
    rq.seed = seedKeyword(o, "seed", rq.seed);
    const std::string out = outKeyword(o);
    o.finish();
    // The CLI's order: the model's own checks, then the run (the model on the system, the true
    // log, the corruption, the files). A path is read by the run, as the CLI's --events.
    analysis::checkMeasureRequest(rq);
    if (!events.is_none()) {
      if (py::isinstance<py::str>(events) || py::hasattr(events, "__fspath__"))
        rq.events_file =
            py::str(py::hasattr(events, "__fspath__") ? events.attr("__fspath__")() : events)
                .cast<std::string>();
      else
        rq.events = eventsArg(events, h.system->contacts());
    }
    rq.out = out;
    const auto system = h.system;
    const analysis::MeasureOutcome outcome = runInterruptibly(
        [&](const std::atomic<bool>& stop, ProgressReport) {
          analysis::MeasureRequest request = rq;
          request.stop = &stop;
          return analysis::runMeasure(*system, request);
        },
        py::none());
    const analysis::CorruptedLog& c = outcome.corrupted;
    // The CLI's summary line as a dict (measure writes no summary.json).
    py::dict summary;
    summary["true_entries"] = outcome.truth.size();
    summary["kept"] = c.kept;
    summary["moved"] = c.moved;
    summary["swapped"] = c.swapped;
    summary["missed"] = c.missed;
    summary["dead_time"] = c.dead_time;
    summary["beyond_horizon"] = c.beyond_horizon;
    summary["spurious"] = c.spurious;
    summary["measured_entries"] = c.measured.size();
    summary["t_end"] = outcome.t_end;
    summary["seed"] = rq.seed;
    py::object r = py::cast(StudyResult{});
    r.attr("summary") = summary;
    r.attr("events") = eventsArray(c.measured);
    r.attr("truth") = eventsArray(outcome.truth);
    r.attr("record") = csvTextArray(analysis::recordCsv(c));
    r.attr("out") = out.empty() ? py::object(py::none()) : py::object(py::str(out));
    return r;
  });
}

}  // namespace

void bindContinuationStudies(py::module_& m) {
  static const std::string continuation_doc = [] {
    const analysis::ContinuationOptions d;
    const analysis::PeriodicGuessSetup g;
    return fmt::format(
        R"doc(continuation(system, *, parameter, from_, to, out=None, switch_branches=False, ...) -> StudyResult

Pseudo-arclength continuation of a periodic orbit of the stroboscopic map, P_k(x; p) - x = 0,
in one parameter: period doublings, folds, Neimark-Sacker points and grazings located, branch
switching at period doublings: `impactkit continue` (docs/periodic.md). continue_ is the same
function (continue is a Python keyword). The GIL is released; Ctrl-C raises KeyboardInterrupt
after the next point and leaves, with out, branches.csv and summary.json ("interrupted": true)
with the points so far.

Returns a StudyResult: summary (summary.json's dict), branches (branches.csv as a structured
array: branch, point, parameter, period_multiple, norm, stable, x_i, mu_i_re, mu_i_im, event),
special_points (summary.json's special_points as columns {{key: array}}: type, branch, point,
parameter, x, multipliers, ...), points (rows of branches.csv), complete, out. The first orbit
not found raises impactkit.NumericalError.

Options (keywords; the CLI's flags in snake_case, the same defaults and checks):
parameter: omega, amplitude, restitution, restitution[i], gap[i], damping (required).
from_, to: the branch starts at from_ and runs toward to (required; from_ is the CLI's --from).
period_multiple={}: k, the first orbit's period is k forcing periods.
x0=None: the first orbit's guess q_1..q_f, u_1..u_f at t = 0 (mod T), at from_.
transient_periods={}: without x0, the master's state after this many forcing periods.
step={:g}: the initial arclength step in (x, p); min_step={:g}: below it a branch ends;
  max_step={:g}: the largest step.
max_points={}: points per branch at most.
corrector_tol={:g}: the corrector has converged when |dy|_inf <= corrector_tol max(1, |y|_inf).
location_tol={:g}: special points located to this in arclength (and so in the parameter).
parameter_step={:g}: the relative step of the central differences dP/dp.
switch_branches=False: at each period doubling, continue the period-2k branch too.
switch_eps={:g}: branch switching starts from x* + eps v (v the eigenvector of mu = -1).
max_period_multiple={}: branch switching up to this period multiple; max_branches={}: branches
  at most.
grazing_velocity_tol={:g}: an impact with |gamma-| below this times the velocity scale is
  grazing (also the first orbit's shooting); grazing_gap_tol={:g}: the first orbit's shooting
  refuses a flight this close to a contact.
grazing_stop={:g}: a branch whose corrector fails where the grazing measure is below this ends
  there as a grazing point.
samples={}: samples per forcing period (event sequence, minimum gaps, norm).
out=None: the study's directory (branches.csv, summary.json, branches.png/svg); None: no files.
no_figure=False: with out, do not run gnuplot.
progress=None: a callable progress(points, bound), bound = max_points (times max_branches with
  switch_branches), called about every 50 ms.
Unknown options raise impactkit.InputError naming them.)doc",
        d.orbit.map.period_multiple, g.transient_periods, d.initial_step, d.min_step, d.max_step,
        d.max_points, d.corrector_tolerance, d.location_tolerance, d.parameter_step, d.switch_eps,
        d.max_period_multiple, d.max_branches, d.orbit.grazing_velocity_tolerance,
        d.orbit.grazing_gap_tolerance, d.grazing_measure_stop, d.orbit.samples_per_period);
  }();
  m.def("continuation", &continuation, py::arg("system"), continuation_doc.c_str());
  m.attr("continue_") = m.attr("continuation");

  static const std::string measure_doc = [] {
    const analysis::MeasurementModel d;
    const analysis::MeasureRequest r;
    return fmt::format(
        R"doc(measure(system, *, t_end=None, events=None, out=None, jitter={:g}, ...) -> StudyResult

The event log an imperfect collision sensor reports: a true log (events, or the master
simulated from the system's master state to t_end) corrupted by timing jitter, latency, a
sampling clock, misses, dead time, spurious impacts and contact swaps, reproducible from seed:
`impactkit measure` (docs/robustness.md). The GIL is released; Ctrl-C raises
KeyboardInterrupt (nothing is written).

Returns a StudyResult: events (the measured log as a structured array t, contact, kind,
gamma_minus, gamma_plus, what observe(events=...) takes: observe(system, t_end=T,
events=measure(...)) replays it), truth (the true log, the same structure), record (the
per-entry record, <out>.record.csv's columns: true_index, detection, t_true, contact_true, kind,
fate, t_measured, contact_measured), summary (the CLI's summary line as a dict: true_entries,
kept, moved, swapped, missed, dead_time, beyond_horizon, spurious, measured_entries, t_end,
seed), out.

Options (keywords; the CLI's flags in snake_case, the same defaults and checks):
t_end=None: the horizon [s]: the master's run, the spurious process and the record's end
  (required without events; default with events: the log's last event).
events=None: the true log: a path (CSV t,contact,kind[,gamma_minus,gamma_plus]), a structured
  array as RunResult.events, or a result with events (simulate()'s); None: the master's.
integrator='{}': the master's integrator: 'cvode' | 'exact'.
jitter={:g}: timing jitter [s]: sigma (gaussian) or half-width (uniform).
jitter_kind='{}': 'gaussian' | 'uniform'.
latency={:g}: constant detection latency d [s].
clock={:g}: sampler period H [s]: times reported at the next tick k H (0: off).
miss={:g}: probability that an impact is not detected.
dead_time={:g}: sensor dead time [s] after a detected impact (per contact).
false_rate={:g}: rate of spurious impacts [1/s] (Poisson process).
false_contact={}: contact of the spurious impacts (-1: uniformly random).
swap={:g}: probability that an impact is reported on another contact (m >= 2).
seed={}: the seed of the counter-based random numbers; an integer in [0, 2^64).
out=None: the measured events.csv; the truth goes to <out>.truth.csv and the record to
  <out>.record.csv (<out> without its .csv); None: no files.
Unknown options raise impactkit.InputError naming them.)doc",
        d.jitter, r.integrator, d.jitter, r.jitter_kind, d.latency, d.clock, d.p_miss, d.dead_time,
        d.false_rate, d.false_contact, d.p_swap, r.seed);
  }();
  m.def("measure", &measure, py::arg("system"), measure_doc.c_str());
}

}  // namespace impactkit::python
