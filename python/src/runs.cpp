/// \file
/// \brief impactkit.impact (one impact of the law, eqs. 12-16), simulate and observe (the
/// master alone, eqs. 8-9; the observer of Section 7, V of eq. 47) and their result types
/// (docs/python.md).

#include <fmt/format.h>

#include <nlohmann/json.hpp>

#include <filesystem>
#include <memory>

#include <pybind11/stl.h>

#include "arrays.hpp"
#include "impactkit/analysis/run_directory.hpp"
#include "impactkit/analysis/run_estimate.hpp"
#include "impactkit/analysis/run_setup.hpp"
#include "impactkit/core/model/single_impact.hpp"
#include "interruptible.hpp"
#include "json_to_python.hpp"
#include "run_keywords.hpp"

namespace impactkit::python {

namespace {

/// The result objects: plain attribute holders (py::dynamic_attr), one class per function.
struct ImpactResult {};
struct RunResult {};

py::object impact(py::handle system_obj, py::handle gamma_minus_obj, py::handle closed_obj,
                  py::handle law_obj, py::handle restitution_obj, double consistency_tolerance) {
  const SystemHandle& h = systemArg(system_obj);
  const auto& system = *h.system;
  const int m = system.contacts();
  core::SingleImpactRequest rq;
  rq.consistency_tolerance = consistency_tolerance;
  rq.law = system.impactLaw();
  if (!law_obj.is_none()) {
    if (!py::isinstance<py::str>(law_obj))
      throw KeywordError("law", "expected 'newton' or 'poisson'");
    rq.law.kind = withKeywords("impact", [&] {
      return laws::impactLawKindFromString(law_obj.cast<std::string>(), "law");
    });
  }
  if (!restitution_obj.is_none()) rq.law.restitution = vectorArg(restitution_obj, "restitution", m);
  rq.gamma_minus = vectorArg(gamma_minus_obj, "gamma_minus", m);
  if (!closed_obj.is_none()) {
    std::vector<int> indices;
    const Eigen::VectorXd c = vectorArg(closed_obj, "closed");
    for (Eigen::Index i = 0; i < c.size(); ++i) {
      if (c(i) != std::floor(c(i)) || std::abs(c(i)) > 1e9)
        throw KeywordError("closed", fmt::format("{:g} is not a contact index", c(i)));
      indices.push_back(static_cast<int>(c(i)));
    }
    rq.closed = indices;
  }
  // The checks and the evaluation are the CLI's (core/model/single_impact.hpp).
  const core::SingleImpact impact =
      withKeywords("impact", [&] { return core::evaluateImpact(system, rq); });
  const laws::ImpactLaw& law = impact.law;
  const laws::ImpactOutcome& outcome = impact.outcome;

  py::object r = py::cast(ImpactResult{});
  r.attr("law") = laws::toString(law.kind);
  r.attr("restitution") = toArray(law.restitution);
  r.attr("closed") = py::cast(impact.closed.indices());
  r.attr("gamma_minus") = toArray(rq.gamma_minus);
  r.attr("gamma_plus") = toArray(outcome.gamma_plus);
  r.attr("Lambda") = toArray(outcome.Lambda);
  const bool poisson = law.kind == laws::ImpactLawKind::Poisson;
  r.attr("Lambda_C") = poisson ? py::object(toArray(outcome.Lambda_C)) : py::none();
  r.attr("Lambda_E") = poisson ? py::object(toArray(outcome.Lambda_E)) : py::none();
  r.attr("gamma_C") = poisson ? py::object(toArray(outcome.gamma_C)) : py::none();
  r.attr("T_minus") = impact.T_minus;
  r.attr("T_plus") = impact.T_plus;
  r.attr("kinematically_consistent") = impact.kinematically_consistent;
  r.attr("complementarity_residual") = outcome.complementarity_residual;
  return r;
}

}  // namespace

RunKeywords runKeywords(KeywordOptions& o) {
  RunKeywords k;
  if (!o.has("t_end")) throw KeywordError("t_end", "required");
  k.t_end = o.number("t_end", 0.0);
  k.out = o.text("out", "");
  if (o.has("out") && k.out.empty()) throw KeywordError("out", "empty path (None: no files)");
  k.names.kind = o.text("integrator", k.names.kind);
  k.sim.integrator.time_stepping.step = o.number("step", k.sim.integrator.time_stepping.step);
  k.names.scheme = o.text("scheme", k.names.scheme);
  k.sim.integrator.time_stepping.theta = o.number("theta", k.sim.integrator.time_stepping.theta);
  k.sim.integrator.rtol = o.number("rtol", k.sim.integrator.rtol);
  k.sim.integrator.atol = o.number("atol", k.sim.integrator.atol);
  k.names.method = o.text("method", k.names.method);
  k.sim.integrator.max_step = o.number("max_step", k.sim.integrator.max_step);
  k.sim.dt_output = o.number("dt_output", k.sim.dt_output);
  k.sim.zeno_velocity_tolerance = o.number("zeno_tolerance", k.sim.zeno_velocity_tolerance);
  k.sim.max_events_per_second = o.integer("max_events_per_second", k.sim.max_events_per_second);
  k.force = o.flag("force", false);
  k.figure = !o.flag("no_figure", false);
  k.progress = o.raw("progress");
  if (!k.progress.is_none() && !PyCallable_Check(k.progress.ptr()))
    throw KeywordError("progress", "expected a callable progress(done, total) or None");
  return k;
}

bool switchKeyword(KeywordOptions& o, const std::string& name, const std::string& field) {
  const py::object v = o.raw(name);
  if (v.is_none()) return false;
  if (py::isinstance<py::bool_>(v)) return v.cast<bool>();
  return core::gatingSwitchFromString(o.text(name, "off"), field);
}

void gateKeywords(KeywordOptions& o, core::GatingOptions& gate) {
  gate.ratio = o.number("gating_window", gate.ratio);
  gate.floor = o.number("gating_floor", gate.floor);
  gate.memory = o.integer("gating_memory", gate.memory);
  gate.reopen_after = o.integer("gating_reopen", gate.reopen_after);
  gate.move = switchKeyword(o, "gating_move", "slave_options.gating.move");
  gate.fill = switchKeyword(o, "gating_fill", "slave_options.gating.fill");
  gate.sync_v = o.number("gating_sync_v", gate.sync_v);
}

core::EventLog eventsArg(py::handle events, int contacts) {
  // A result holding a log (measure's, simulate's): its events.
  const py::object obj = !py::isinstance<py::str>(events) && !py::isinstance<py::array>(events) &&
                                 py::hasattr(events, "events")
                             ? py::object(events.attr("events"))
                             : py::reinterpret_borrow<py::object>(events);
  if (py::isinstance<py::str>(obj) || py::hasattr(obj, "__fspath__")) {
    const std::string path =
        py::str(py::hasattr(obj, "__fspath__") ? obj.attr("__fspath__")() : obj);
    try {
      const py::gil_scoped_release release;
      return core::EventLog::readCsvFile(path, contacts);
    } catch (const core::EventLogError& e) {
      throw KeywordError("events", e.what());
    }
  }
  const py::module_ numpy = py::module_::import("numpy");
  const py::array arr = numpy.attr("asarray")(obj);
  const py::object names = arr.dtype().attr("names");
  auto hasField = [&](const char* f) {
    return !names.is_none() && py::cast<py::tuple>(names).contains(py::str(f));
  };
  if (!hasField("t") || !hasField("contact") || !hasField("kind") || arr.ndim() != 1)
    throw KeywordError("events",
                       "expected a path or a 1-d structured array with fields t, "
                       "contact, kind (as impactkit's run results' events)");
  const Eigen::VectorXd t = vectorArg(py::object(arr[py::str("t")]), "events.t");
  const Eigen::VectorXd contact = vectorArg(py::object(arr[py::str("contact")]), "events.contact");
  const bool gammas = hasField("gamma_minus") && hasField("gamma_plus");
  Eigen::VectorXd gm, gp;
  if (gammas) {
    // NaN (unknown, a measured log) is allowed here: only the time and contact must be finite.
    auto column = [&](const char* f) {
      const auto a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(
          numpy.attr("asarray")(arr[py::str(f)], "float64"));
      return Eigen::VectorXd(Eigen::Map<const Eigen::VectorXd>(a.data(), a.size()));
    };
    gm = column("gamma_minus");
    gp = column("gamma_plus");
  }
  const py::list kinds = arr[py::str("kind")].attr("tolist")();
  core::EventLog log(contacts);
  for (Eigen::Index i = 0; i < t.size(); ++i) {
    core::Event e;
    e.t = t(i);
    if (contact(i) != std::floor(contact(i)))
      throw KeywordError("events",
                         fmt::format("row {}: contact {:g} is not an integer", i, contact(i)));
    e.contact = static_cast<int>(contact(i));
    py::object kind = kinds[static_cast<std::size_t>(i)];
    if (py::isinstance<py::bytes>(kind)) kind = kind.attr("decode")("ascii");
    try {
      e.kind = core::eventKindFromString(py::str(kind));
      e.gamma_minus = gammas ? gm(i) : std::numeric_limits<double>::quiet_NaN();
      e.gamma_plus = gammas ? gp(i) : std::numeric_limits<double>::quiet_NaN();
      log.append(e);
    } catch (const std::invalid_argument& err) {
      throw KeywordError("events", fmt::format("row {}: {}", i, err.what()));
    }
  }
  return log;
}

py::array eventsArray(const core::EventLog& log) {
  const py::module_ numpy = py::module_::import("numpy");
  py::list fields;
  fields.append(py::make_tuple("t", "f8"));
  fields.append(py::make_tuple("contact", "i4"));
  fields.append(py::make_tuple("kind", "U12"));
  fields.append(py::make_tuple("gamma_minus", "f8"));
  fields.append(py::make_tuple("gamma_plus", "f8"));
  const auto n = static_cast<py::ssize_t>(log.size());
  py::array out = numpy.attr("zeros")(n, numpy.attr("dtype")(fields));
  Eigen::VectorXd t(n), gm(n), gp(n);
  py::array_t<int> contact(n);
  py::list kinds;
  for (py::ssize_t i = 0; i < n; ++i) {
    const auto& e = log.events()[static_cast<std::size_t>(i)];
    t(i) = e.t;
    gm(i) = e.gamma_minus;
    gp(i) = e.gamma_plus;
    contact.mutable_data()[i] = e.contact;
    kinds.append(core::toString(e.kind));
  }
  out[py::str("t")] = toArray(t);
  out[py::str("contact")] = contact;
  out[py::str("kind")] = numpy.attr("array")(kinds, "U12");
  out[py::str("gamma_minus")] = toArray(gm);
  out[py::str("gamma_plus")] = toArray(gp);
  return out;
}

namespace {

/// The table as an n x columns float64 array owning the moved values (no copy).
py::array tableArray(analysis::RunTable& table) {
  auto* values = new std::vector<double>(std::move(table.values));
  const py::capsule owner(values, [](void* p) { delete static_cast<std::vector<double>*>(p); });
  const auto cols = static_cast<py::ssize_t>(table.columns.size());
  const auto rows = cols == 0 ? 0 : static_cast<py::ssize_t>(values->size()) / cols;
  const auto s = static_cast<py::ssize_t>(sizeof(double));
  return py::array(py::dtype::of<double>(), {rows, cols}, {s * cols, s}, values->data(), owner);
}

/// Sets r.<name> to the columns stem1..stemN of the table (a view; none: None), `vector`: as a
/// 1-d array when the stem is a single column without an index ("V").
void setColumns(py::object& r, const char* name, const py::array& data,
                const std::vector<std::string>& columns, const std::string& stem, bool single) {
  py::ssize_t first = -1, count = 0;
  for (std::size_t j = 0; j < columns.size(); ++j) {
    const std::string& c = columns[j];
    const bool match = single ? c == stem
                              : c.size() > stem.size() && c.compare(0, stem.size(), stem) == 0 &&
                                    std::isdigit(static_cast<unsigned char>(c[stem.size()]));
    if (match) {
      if (first < 0) first = static_cast<py::ssize_t>(j);
      ++count;
    }
  }
  if (first < 0) {
    r.attr(name) = py::none();
    return;
  }
  const py::object all = py::slice(py::none(), py::none(), py::none());
  r.attr(name) = single ? py::object(data[py::make_tuple(all, first)])
                        : py::object(data[py::make_tuple(all, py::slice(first, first + count, 1))]);
}

py::object runResult(analysis::RunOutcome& outcome, analysis::RunTable& table,
                     const std::string& out, bool simulate) {
  py::object r = py::cast(RunResult{});
  const py::array data = tableArray(table);
  const auto& cols = table.columns;
  r.attr("columns") = py::cast(cols);
  r.attr("table") = data;
  const py::object all = py::slice(py::none(), py::none(), py::none());
  r.attr("t") = py::object(data[py::make_tuple(all, 0)]);
  const py::module_ numpy = py::module_::import("numpy");
  r.attr("kind") = numpy.attr("array")(py::make_tuple("grid", "pre", "post"))
                       .attr("__getitem__")(data[py::make_tuple(all, 1)].attr("astype")("int64"));
  if (simulate) {
    setColumns(r, "q", data, cols, "q_m", false);
    setColumns(r, "u", data, cols, "u_m", false);
    setColumns(r, "g", data, cols, "g_m", false);
  } else {
    setColumns(r, "q_m", data, cols, "q_m", false);
    setColumns(r, "u_m", data, cols, "u_m", false);
    setColumns(r, "g_m", data, cols, "g_m", false);
    setColumns(r, "q_s", data, cols, "q_s", false);
    setColumns(r, "u_s", data, cols, "u_s", false);
    setColumns(r, "g_s", data, cols, "g_s", false);
    setColumns(r, "V", data, cols, "V", true);
    setColumns(r, "V_i", data, cols, "V_", false);
  }
  r.attr("events") = eventsArray(outcome.result.log);
  // summary.json's text parsed back: the same doubles (its numbers are shortest round-trip text).
  r.attr("summary") = jsonToPython(nlohmann::json::parse(outcome.summary_json));
  r.attr("out") = out.empty() ? py::object(py::none()) : py::object(py::str(out));
  return r;
}

/// Runs `rq` in memory or into `k.out`, without the GIL, interruptibly (interruptible.hpp).
py::object run(const SystemHandle& h, analysis::RunRequest rq, const RunKeywords& k,
               bool simulate) {
  rq.out_dir = k.out;
  rq.system_label = h.label;
  rq.figure = k.figure;
  analysis::RunTable table;
  rq.table = &table;
  const auto system = h.system;
  const double t_end = k.t_end;
  analysis::RunOutcome outcome = runInterruptibly(
      [&](const std::atomic<bool>& stop, ProgressReport report) {
        analysis::RunRequest request = rq;
        request.stop = &stop;
        request.progress = [report, t_end](double t, std::size_t) { report(t, t_end); };
        return analysis::runToDirectory(*system, request);
      },
      k.progress);
  return runResult(outcome, table, k.out, simulate);
}

void checkLimits(const SystemHandle& h, const RunKeywords& k, bool has_master, bool has_slave) {
  if (k.force) return;
  analysis::checkRunLimits(analysis::estimateRun(*h.system, k.t_end, k.sim, has_master, has_slave),
                           k.sim);
}

py::object simulate(py::handle system_obj, const py::kwargs& kwargs) {
  const SystemHandle& h = systemArg(system_obj);
  return withKeywords("simulate", [&] {
    KeywordOptions o("simulate", kwargs);
    RunKeywords k = runKeywords(o);
    o.finish();
    analysis::checkRunOptions(k.t_end, k.names, k.sim);
    analysis::RunRequest rq = analysis::simulateRequest(*h.system, k.t_end, k.sim);
    checkLimits(h, k, true, false);
    return run(h, std::move(rq), k, true);
  });
}

py::object observe(py::handle system_obj, const py::kwargs& kwargs) {
  const SystemHandle& h = systemArg(system_obj);
  const int f = h.system->dofs();
  return withKeywords("observe", [&] {
    KeywordOptions o("observe", kwargs);
    RunKeywords k = runKeywords(o);
    analysis::ObserveSetup setup;
    const std::string slave_law = o.text("slave_law", "");
    if (!slave_law.empty())
      setup.slave_law = laws::impactLawKindFromString(slave_law, "slave_options.law");
    setup.gating.kind = core::gatingKindFromString(o.text("gating", "none"));
    gateKeywords(o, setup.gating);
    setup.latency_compensation = o.number("latency_compensation", 0.0);
    if (o.has("slave_q0")) setup.slave_q0 = vectorArg(o.raw("slave_q0"), "slave_q0", f);
    if (o.has("slave_u0")) setup.slave_u0 = vectorArg(o.raw("slave_u0"), "slave_u0", f);
    const py::object events = o.raw("events");
    o.finish();
    analysis::checkRunOptions(k.t_end, k.names, k.sim);
    if (!events.is_none()) setup.events = eventsArg(events, h.system->contacts());
    analysis::RunRequest rq = analysis::observeRequest(*h.system, setup, k.t_end, k.sim);
    checkLimits(h, k, rq.mode != analysis::RunMode::ObserveLog, true);
    return run(h, std::move(rq), k, false);
  });
}

}  // namespace

void bindRuns(py::module_& m) {
  py::class_<ImpactResult>(m, "ImpactResult", py::dynamic_attr(),
                           "What impact() returns: the fields of `impactkit impact`'s JSON.");
  m.def("impact", &impact, py::arg("system"), py::arg("gamma_minus"),
        py::arg("closed") = py::none(), py::arg("law") = py::none(),
        py::arg("restitution") = py::none(), py::arg("consistency_tolerance") = 1e-12,
        R"doc(One impact of the system's law (eqs. 12-16), as `impactkit impact` prints it.

gamma_minus: the pre-impact constraint velocities (m); closed: the closed contacts (indices from
0, default all); law: 'newton' | 'poisson' and restitution (m numbers in [0, 1]) override the
system's; gamma+_i >= -consistency_tolerance * max(|gamma-|_inf, 1) counts as kinematically
consistent (tolerance in [0, 1e-3]).

Returns an ImpactResult: law, restitution, closed, gamma_minus, gamma_plus, Lambda (and, for
Poisson, Lambda_C, Lambda_E, gamma_C; else None), T_minus, T_plus (the constraint kinetic
energies 1/2 gamma^T G^-1 gamma), kinematically_consistent, complementarity_residual.)doc");

  py::class_<RunResult>(m, "RunResult", py::dynamic_attr(),
                        R"doc(What simulate() and observe() return.

t (n), kind (n: 'grid' | 'pre' | 'post', the samples before and after each event), and for
simulate: q, u (n x f), g (n x m), the master; for observe: q_m, u_m, g_m (the master; None
when the slave replays a log), q_s, u_s, g_s (the slave), V (n, eq. 47), V_i (n x f, modal,
eq. 53). All are views of `table` (n x len(columns)), trajectory.csv's columns as numbers
(kind as 0, 1, 2). events: a structured array (t, contact, kind, gamma_minus, gamma_plus), the
run's events.csv; summary: a dict, summary.json's keys and values; out: the run directory or
None.)doc");
  static const std::string run_options = [] {
    const core::SimulationOptions d;
    const analysis::IntegratorNames n;
    return fmt::format(R"doc(
t_end: the simulated horizon [s] (required, finite, > 0).
out=None: None runs in memory and writes nothing; a directory gets what the CLI writes there
  (trajectory.csv, events.csv, summary.json, figure.png/svg unless no_figure), and the run owns it.
integrator='{}': 'cvode' | 'exact' (the closed-form flow of each mode) | 'timestep'.
step={:g}: the time stepper's h [s] (integrator='timestep').
scheme='{}': 'v-preserving' | 'moreau-jean' (integrator='timestep').
theta={:g}: Moreau-Jean's theta in [0.5, 1].
rtol={:g}: CVODE relative tolerance in [2.2e-16, 1e-2]; atol={:g}: absolute, in (0, 1e-2].
method='{}': CVODE 'adams' | 'bdf'.
max_step={:g}: the largest CVODE step [s] (0: 1/8 of the shortest natural/forcing period).
dt_output={:g}: the output grid spacing [s].
zeno_tolerance={:g}: impacts slower than this fraction of the velocity scale end an
  accumulation; in (0, 1e-2].
max_events_per_second={}: a run with more events in one simulated second stops with an error.
force=False: run although the estimated output or work exceeds the limits (docs/simulation.md).
no_figure=False: with out, do not run gnuplot.
progress=None: a callable progress(t, t_end), called about every 50 ms from the calling thread.
)doc",
                       n.kind, d.integrator.time_stepping.step, n.scheme,
                       d.integrator.time_stepping.theta, d.integrator.rtol, d.integrator.atol,
                       n.method, d.integrator.max_step, d.dt_output, d.zeno_velocity_tolerance,
                       d.max_events_per_second);
  }();
  static const std::string simulate_doc =
      "simulate(system, *, t_end, out=None, ...) -> RunResult\n\nThe master alone (geometric "
      "constraints, eqs. 8-9), event-driven: `impactkit simulate`. The GIL is released; Ctrl-C "
      "raises KeyboardInterrupt (with out, the directory is left whole, summary.json status "
      "'interrupted').\n\nOptions (keywords; the CLI's flags in snake_case, the same defaults):" +
      run_options + "\nUnknown options raise impactkit.InputError naming them.";
  m.def("simulate", &simulate, py::arg("system"), simulate_doc.c_str());
  static const std::string observe_doc = [] {
    const core::GatingOptions g;
    return "observe(system, *, t_end, out=None, events=None, ...) -> RunResult\n\nThe "
           "collision-time observer (Section 7): the master and the slave with switched "
           "kinematic constraints driven by the master's collision times, V(t) of eq. 47 and its "
           "modal parts: `impactkit observe`. With events, the slave replays that log alone. "
           "The GIL is released; Ctrl-C raises KeyboardInterrupt (with out, the directory is "
           "left whole, summary.json status 'interrupted').\n\nOptions (keywords; the CLI's "
           "flags in snake_case, the same defaults):" +
           run_options +
           fmt::format(
               R"doc(events=None: a measured event log to replay instead of a master run: a path
  (CSV t,contact,kind[,gamma_minus,gamma_plus]), a structured array with fields t, contact,
  kind (as RunResult.events), or a result with events (measure()'s, simulate()'s).
slave_q0=None, slave_u0=None: the slave's initial state (default: the system's; the other
  zeros when one is given).
slave_law=None: 'poisson' | 'newton' (default: the system's; newton is the negative control).
latency_compensation=0: with events, apply each event at t - D.
gating='none': 'none' (the paper's observer) | 'window' (docs/robustness.md).
gating_window={:g}: the window ratio W; gating_floor={:g}: its absolute part.
gating_memory={}: applied impacts in the residual estimate; gating_reopen={}: rejected
  impacts after which the gate warms up again (0: never).
gating_move='off', gating_fill='off': 'on' | 'off' (or True/False): with events, move
  accepted impacts to the slave's own crossing / fill in missed ones.
gating_sync_v={:g}: V_hat at or below which moves and fills act.
Unknown options raise impactkit.InputError naming them.)doc",
               g.ratio, g.floor, g.memory, g.reopen_after, g.sync_v);
  }();
  m.def("observe", &observe, py::arg("system"), observe_doc.c_str());
}

}  // namespace impactkit::python
