/// \file
/// \brief The studies of impactkit from Python (docs/python.md): montecarlo (Theorem 1 sampled
/// over slave initial states, V of eq. 47), its options assembled and validated by the function
/// the CLI calls (analysis/study_setup.hpp), its files written by the same code, run without the
/// GIL and interruptibly (interruptible.hpp).

#include <fmt/format.h>

#include <nlohmann/json.hpp>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <string>
#include <vector>

#include <pybind11/complex.h>
#include <pybind11/eigen.h>
#include <pybind11/stl.h>

#include "arrays.hpp"
#include "impactkit/analysis/atomic_file.hpp"
#include "impactkit/analysis/lyapunov_study.hpp"
#include "impactkit/analysis/monte_carlo.hpp"
#include "impactkit/analysis/periodic_orbit.hpp"
#include "impactkit/analysis/periodic_report.hpp"
#include "impactkit/analysis/study_setup.hpp"
#include "impactkit/core/io/io_error.hpp"
#include "impactkit/laws/errors.hpp"
#include "interruptible.hpp"
#include "json_to_python.hpp"
#include "run_keywords.hpp"
#include "studies.hpp"

namespace impactkit::python {

namespace fs = std::filesystem;

StudyDirectory::StudyDirectory(const std::string& out) : path_(out) {
  if (!path_.empty()) return;
  std::string pattern = (fs::temp_directory_path() / "impactkit-study-XXXXXX").string();
  if (::mkdtemp(pattern.data()) == nullptr)
    throw core::IoError("cannot create a temporary study directory in " +
                        fs::temp_directory_path().string());
  path_ = pattern;
  temporary_ = true;
}

StudyDirectory::~StudyDirectory() {
  std::error_code ignored;
  if (temporary_) fs::remove_all(path_, ignored);
}

py::object studyResult(const StudyDirectory& dir, const nlohmann::json& summary) {
  py::object r = py::cast(StudyResult{});
  r.attr("summary") = jsonToPython(summary);
  r.attr("out") =
      dir.temporary() ? py::object(py::none()) : py::object(py::str(dir.path().string()));
  return r;
}

nlohmann::json readJsonFile(const fs::path& file) {
  std::ifstream in(file);
  if (!in) throw core::IoError("cannot read " + file.string());
  return nlohmann::json::parse(in);
}

py::object csvArray(const fs::path& file) {
  if (!fs::exists(file)) return py::none();
  const py::module_ numpy = py::module_::import("numpy");
  return numpy.attr("genfromtxt")(file.string(), py::arg("delimiter") = ",",
                                  py::arg("names") = true, py::arg("dtype") = py::none(),
                                  py::arg("encoding") = "utf-8", py::arg("ndmin") = 1);
}

std::uint64_t seedKeyword(KeywordOptions& o, const std::string& name, std::uint64_t fallback) {
  if (!o.has(name)) return fallback;
  const py::object v = o.raw(name);
  if (py::isinstance<py::bool_>(v) || !py::hasattr(v, "__index__"))
    throw KeywordError(name, "expected an integer in [0, 2^64), got " +
                                 std::string(py::str(v.get_type().attr("__name__"))));
  const py::int_ value = v.attr("__index__")();
  if (value < py::int_(0) || value >= py::int_(1).attr("__lshift__")(64))
    throw KeywordError(name, value.attr("__str__")().cast<std::string>() + " is not in [0, 2^64)");
  return value.cast<std::uint64_t>();
}

std::string outKeyword(KeywordOptions& o) {
  const std::string out = o.text("out", "");
  if (o.has("out") && out.empty()) throw KeywordError("out", "empty path (None: no files)");
  return out;
}

py::object progressKeyword(KeywordOptions& o) {
  py::object progress = o.raw("progress");
  if (!progress.is_none() && !PyCallable_Check(progress.ptr()))
    throw KeywordError("progress", "expected a callable progress(done, total) or None");
  return progress;
}

std::vector<std::pair<double, double>> boxKeyword(KeywordOptions& o, const std::string& name) {
  std::vector<std::pair<double, double>> box;
  const py::object v = o.raw(name);
  if (v.is_none()) return box;
  const Eigen::MatrixXd m = matrixArg(v, name);
  if (m.cols() != 2)
    throw KeywordError(
        name, fmt::format("{} x {}: expected one (lo, hi) pair per component", m.rows(), m.cols()));
  for (Eigen::Index i = 0; i < m.rows(); ++i) box.emplace_back(m(i, 0), m(i, 1));
  return box;
}

py::dict jsonLinesColumns(const fs::path& file, const std::vector<std::string>& order_keys) {
  std::ifstream in(file);
  if (!in) throw core::IoError("cannot read " + file.string());
  std::vector<nlohmann::json> lines;
  for (std::string line; std::getline(in, line);)
    if (!line.empty()) lines.push_back(nlohmann::json::parse(line));
  std::stable_sort(lines.begin(), lines.end(), [&](const auto& a, const auto& b) {
    for (const auto& key : order_keys) {
      const long long x = a.value(key, 0LL), y = b.value(key, 0LL);
      if (x != y) return x < y;
    }
    return false;
  });
  return jsonColumns(lines);
}

py::dict jsonColumns(const std::vector<nlohmann::json>& lines) {
  py::dict columns;
  if (lines.empty()) return columns;
  const py::module_ numpy = py::module_::import("numpy");
  for (auto it = lines.front().begin(); it != lines.front().end(); ++it) {
    nlohmann::json column = nlohmann::json::array();
    bool numbers = true;
    for (const auto& l : lines) {
      column.push_back(l.contains(it.key()) ? l[it.key()] : nullptr);
      numbers = numbers && (column.back().is_number() || column.back().is_null());
    }
    // A number that may be missing (a trial's sync_time: null when it never synchronised): NaN.
    if (numbers)
      for (auto& v : column)
        if (v.is_null()) v = std::numeric_limits<double>::quiet_NaN();
    py::object values = jsonToPython(column);
    try {
      values = numpy.attr("asarray")(values);
    } catch (py::error_already_set&) {
      values = numpy.attr("array")(values, "object");  // ragged: one object per line
    }
    columns[py::str(it.key())] = values;
  }
  return columns;
}

std::vector<std::string> textList(KeywordOptions& o, const std::string& name) {
  std::vector<std::string> out;
  const py::object v = o.raw(name);
  if (v.is_none()) return out;
  if (py::isinstance<py::str>(v)) return {v.cast<std::string>()};
  if (!py::isinstance<py::list>(v) && !py::isinstance<py::tuple>(v))
    throw KeywordError(name, "expected a string or a list of strings");
  for (auto item : v) {
    if (!py::isinstance<py::str>(item)) throw KeywordError(name, "expected a list of strings");
    out.push_back(item.cast<std::string>());
  }
  return out;
}

namespace {

py::object montecarlo(py::handle system_obj, const py::kwargs& kwargs) {
  const SystemHandle& h = systemArg(system_obj);
  return withKeywords("montecarlo", [&] {
    KeywordOptions o("montecarlo", kwargs);
    analysis::MonteCarloOptions mc;
    analysis::MonteCarloSetup setup;
    setup.integrator_given = o.has("integrator");
    RunKeywords k = runKeywords(o);
    mc.trials = o.integer("trials", mc.trials);
    mc.seed = seedKeyword(o, "seed", mc.seed);
    mc.threads = o.integer("threads", mc.threads);
    setup.box = boxKeyword(o, "slave_box");
    if (o.has("slave_gauss")) {
      const Eigen::VectorXd s = vectorArg(o.raw("slave_gauss"), "slave_gauss");
      setup.sigma.assign(s.data(), s.data() + s.size());
    }
    setup.center = o.text("center", setup.center);
    setup.vary = textList(o, "vary");
    mc.trials_per_master = o.integer("trials_per_master", mc.trials_per_master);
    mc.pairs = o.integer("pairs", mc.pairs);
    mc.sync_tolerance = o.number("sync_tol", mc.sync_tolerance);
    setup.control = o.text("control", setup.control);
    setup.path = o.text("path", setup.path);
    mc.resume = o.flag("resume", false);
    o.finish();
    // The CLI's order: the run options, the limits, the study's choices, then runMonteCarlo's
    // own checks.
    analysis::checkRunOptions(k.t_end, k.names, k.sim);
    if (mc.resume && k.out.empty())
      throw KeywordError("resume", "needs out (the directory of the study to continue)");
    mc.t_end = k.t_end;
    mc.simulation = k.sim;
    analysis::checkMonteCarloLimits(*h.system, mc, k.force);
    const core::SystemDescription& description = h.system->description();
    analysis::applyMonteCarloSetup(setup, description, mc);
    const StudyDirectory dir(k.out);
    mc.out = dir.path();
    mc.figure = k.figure && !dir.temporary();
    mc.command_line = "impactkit.montecarlo(" + h.label + ", ...)";
    const analysis::MonteCarloOutcome outcome = runInterruptibly(
        [&](const std::atomic<bool>& stop, ProgressReport report) {
          analysis::MonteCarloOptions options = mc;
          options.stop = &stop;
          options.on_progress = report.sink();
          return analysis::runMonteCarlo(description, options);
        },
        k.progress);
    py::object r = studyResult(dir, readJsonFile(dir.path() / "summary.json"));
    r.attr("trials") = jsonLinesColumns(dir.path() / "trials.jsonl", {"index"});
    r.attr("trials_done") = outcome.trials_done;
    r.attr("trials_failed") = outcome.trials_failed;
    r.attr("complete") = outcome.complete;
    r.attr("fraction_synchronized") = outcome.fraction_synchronized;
    return r;
  });
}

/// The options of periodic (the CLI's flags in snake_case) and the orbit's guess.
struct PeriodicKeywords {
  analysis::PeriodicOrbitOptions orbit;
  analysis::PeriodicGuessSetup guess;
  std::string out;
  bool figure = true;
  py::object progress = py::none();
};

PeriodicKeywords periodicKeywords(KeywordOptions& o) {
  PeriodicKeywords k;
  auto& orbit = k.orbit;
  orbit.map.period_multiple = o.integer("period_multiple", orbit.map.period_multiple);
  if (o.has("x0")) k.guess.x0 = vectorArg(o.raw("x0"), "x0");
  k.guess.from_run = o.number("from_run", k.guess.from_run);
  if (o.has("from_run") && k.guess.from_run < 0.0)
    throw KeywordError("from_run", "must be a finite number >= 0");
  k.guess.transient_periods = o.integer("transient_periods", k.guess.transient_periods);
  orbit.tolerance = o.number("tolerance", orbit.tolerance);
  orbit.max_iterations = o.integer("max_iterations", orbit.max_iterations);
  orbit.grazing_gap_tolerance = o.number("grazing_gap_tol", orbit.grazing_gap_tolerance);
  orbit.grazing_velocity_tolerance =
      o.number("grazing_velocity_tol", orbit.grazing_velocity_tolerance);
  orbit.samples_per_period = o.integer("samples", orbit.samples_per_period);
  k.out = outKeyword(o);
  k.figure = !o.flag("no_figure", false);
  k.progress = progressKeyword(o);
  return k;
}

py::object periodic(py::handle system_obj, const py::kwargs& kwargs) {
  const SystemHandle& h = systemArg(system_obj);
  return withKeywords("periodic", [&] {
    KeywordOptions o("periodic", kwargs);
    PeriodicKeywords k = periodicKeywords(o);
    o.finish();
    // The CLI's order: the orbit's options, the map, the guess (analysis/study_setup.hpp).
    k.orbit.map.tangent.grazing_tolerance = k.orbit.grazing_velocity_tolerance;
    analysis::validatePeriodicOrbitOptions(k.orbit);
    const auto system = h.system;
    const analysis::StroboscopicMap map(*system, k.orbit.map);
    const std::string command_line = "impactkit.periodic(" + h.label + ", ...)";
    struct Found {
      analysis::PeriodicGuess guess;
      analysis::PeriodicOrbit orbit;
      std::string summary;
    };
    const Found found = runInterruptibly(
        [&](const std::atomic<bool>& stop, ProgressReport report) {
          Found f;
          f.guess = analysis::periodicInitialGuess(map, system->description(), k.guess);
          analysis::PeriodicOrbitOptions options = k.orbit;
          const double iterations = options.max_iterations;
          options.on_iterate = [&stop, report, iterations](const analysis::NewtonIterate& it) {
            report(it.iteration, iterations);
            return !stop.load();
          };
          f.orbit = analysis::findPeriodicOrbit(map, f.guess.x, options);
          if (!k.out.empty()) {
            analysis::prepareOutputDirectory(k.out, analysis::periodicOutputFiles());
            analysis::writePeriodicOutputs(k.out, *system, f.orbit, k.orbit, f.guess.x,
                                           f.guess.source, command_line, k.figure);
          }
          f.summary = analysis::periodicSummaryJson(*system, f.orbit, k.orbit, f.guess.x,
                                                    f.guess.source, command_line);
          return f;
        },
        k.progress);
    const analysis::PeriodicOrbit& orbit = found.orbit;
    py::object r = py::cast(StudyResult{});
    r.attr("summary") = jsonToPython(nlohmann::json::parse(found.summary));
    r.attr("x0") = toArray(orbit.x0);
    r.attr("guess") = toArray(found.guess.x);
    r.attr("period") = orbit.period;
    r.attr("stable") = orbit.stable;
    py::list mus;
    for (const auto& mu : orbit.multipliers) mus.append(py::cast(mu.mu));
    r.attr("multipliers") = py::module_::import("numpy").attr("array")(mus, "complex128");
    const Eigen::MatrixXd monodromy = orbit.monodromy;
    r.attr("monodromy") = py::cast(monodromy);
    // One period sampled (orbit.csv's numbers): t, kind (0 grid, 1 before, 2 after an event),
    // x = (q, u) and g per sample.
    const auto n = static_cast<Eigen::Index>(orbit.samples.size());
    const Eigen::Index dim = n ? orbit.samples.front().x.size() : 0;
    const Eigen::Index m = n ? orbit.samples.front().g.size() : 0;
    Eigen::VectorXd t(n), kind(n);
    Eigen::MatrixXd x(n, dim), g(n, m);
    for (Eigen::Index i = 0; i < n; ++i) {
      const auto& sample = orbit.samples[static_cast<std::size_t>(i)];
      t(i) = sample.t;
      kind(i) = sample.kind;
      x.row(i) = sample.x.transpose();
      g.row(i) = sample.g.transpose();
    }
    r.attr("t") = toArray(t);
    r.attr("kind") = toArray(kind).attr("astype")("int64");
    r.attr("x") = py::cast(x);
    r.attr("g") = py::cast(g);
    r.attr("out") = k.out.empty() ? py::object(py::none()) : py::object(py::str(k.out));
    return r;
  });
}

py::object lyapunov(py::handle system_obj, const py::kwargs& kwargs) {
  const SystemHandle& h = systemArg(system_obj);
  return withKeywords("lyapunov", [&] {
    KeywordOptions o("lyapunov", kwargs);
    const bool integrator_given = o.has("integrator");
    RunKeywords k = runKeywords(o);
    analysis::LyapunovStudyOptions so;
    auto& sp = so.spectrum;
    sp.transient = o.number("transient", 0.0);
    sp.exponents = o.integer("exponents", sp.exponents);
    sp.renormalise = o.number("renormalise", sp.renormalise);
    sp.windows = o.integer("windows", sp.windows);
    sp.finite_time_intervals = o.integer("ft_intervals", sp.finite_time_intervals);
    sp.histogram_bins = o.integer("bins", sp.histogram_bins);
    sp.capture_rank_tolerance = o.number("capture_tol", sp.capture_rank_tolerance);
    so.checkpoint_every = o.integer("checkpoint_every", so.checkpoint_every);
    so.observer = o.flag("observer", false);
    so.observer_options.interval = o.number("observer_interval", 1.0);
    so.observer_options.size = o.number("observer_size", 1e-6);
    so.montecarlo = o.text("montecarlo", "");
    so.resume = o.flag("resume", false);
    o.finish();
    // The exact tangent by default (integrator='cvode': the CVODE tangent, its cross-check), as
    // in the CLI.
    if (!integrator_given) k.names.kind = "exact";
    analysis::checkRunOptions(k.t_end, k.names, k.sim);
    if (so.resume && k.out.empty())
      throw KeywordError("resume", "needs out (the directory of the run to continue)");
    sp.t_end = k.t_end;
    so.tangent.simulation = k.sim;
    analysis::prepareLyapunovStudy(*h.system, so, k.force);
    const StudyDirectory dir(k.out);
    so.out = dir.path();
    so.figure = k.figure && !dir.temporary();
    so.command_line = "impactkit.lyapunov(" + h.label + ", ...)";
    so.system_label = h.label;
    const auto system = h.system;
    const core::InitialState master = *system->description().master;
    const analysis::LyapunovStudyOutcome outcome = runInterruptibly(
        [&](const std::atomic<bool>& stop, ProgressReport report) {
          analysis::LyapunovStudyOptions options = so;
          options.stop = &stop;
          options.on_progress = report.sink();
          return analysis::runLyapunovStudy(*system, master, options);
        },
        k.progress);
    if (!outcome.complete)
      throw laws::NumericalError(
          "lyapunov: the study stopped before its end (checkpoint.json "
          "keeps the work; resume=True continues)");
    py::object r = studyResult(dir, readJsonFile(dir.path() / "summary.json"));
    r.attr("exponents") = toArray(outcome.spectrum.exponents);
    r.attr("uncertainty") = toArray(outcome.spectrum.uncertainty);
    r.attr("observer_exponent") =
        outcome.observer ? py::object(py::float_(outcome.observer->exponent)) : py::none();
    r.attr("running") = csvArray(dir.path() / "running.csv");
    r.attr("windows") = csvArray(dir.path() / "windows.csv");
    r.attr("histogram") = csvArray(dir.path() / "histogram.csv");
    return r;
  });
}

}  // namespace

void bindStudies(py::module_& m) {
  py::class_<StudyResult>(m, "StudyResult", py::dynamic_attr(),
                          R"doc(What a study (montecarlo, ...) returns.

summary: a dict, the study's summary.json (the same keys and numbers, written by the same code);
the study's tables as numpy arrays (montecarlo: trials, a dict of one array per key of
trials.jsonl, the trials in index order); out: the study's directory, or None when it ran in a
temporary one (removed).)doc");

  static const std::string montecarlo_doc = [] {
    const analysis::MonteCarloOptions d;
    return fmt::format(
        R"doc(montecarlo(system, *, t_end, trials={}, out=None, resume=False, ...) -> StudyResult

A Monte-Carlo study of attractive incremental stability (Definition 1, Theorem 1): many slaves,
each driven by a master's collision times alone, from random initial states: `impactkit
montecarlo`. The GIL is released; Ctrl-C raises KeyboardInterrupt and leaves, with out, a study
that resume=True finishes (every finished trial is kept in trials.jsonl).

Returns a StudyResult: summary (summary.json), trials ({{key: array}}, trials.jsonl's columns),
trials_done, trials_failed, complete, fraction_synchronized, out.

Options (keywords; the CLI's flags in snake_case, the same defaults and checks):
t_end: the horizon of every trial [s] (required, finite, > 0).
trials={}: the number of slave trials (>= 1).
seed={}: trial i's random stream depends only on (seed, i); an integer in [0, 2^64).
threads={}: worker threads: 0 = one per hardware thread, or 1..4 x the hardware threads.
slave_box=None: uniform offsets, one (lo, hi) pair per component of (q0, u0) (2f pairs; default
  (-1, 1) each); slave_gauss=None: N(0, sigma^2) offsets, 2f sigmas (excludes slave_box).
center='slave': 'slave' | 'master': the center of the draws.
vary=None: master parameters 'KEY=lo:hi' (a string or a list), drawn per master (restitution,
  forcing_amplitude, forcing_omega, damping_scale, master.q0.I, master.u0.I).
trials_per_master={}: consecutive trials sharing one master run (0: all without vary, 1 with).
pairs={}: also follow this many pairs of slaves under the same chi.
sync_tol={:g}: synchronised once V <= sync_tol * V0 to the end; in (0, 1e-2].
control='none': negative control: 'none' | 'newton-slave' | 'hold-closed:CONTACT,T'.
path='auto': 'auto' (the ensemble unless integrator is 'cvode' or 'timestep') | 'ensemble' |
  'per-trial'.
out=None: the study's directory (study.json, trials.jsonl, summary.json, report.md, figures);
  None: a temporary directory, removed after the call.
resume=False: continue the study in out: run only the trials missing from trials.jsonl
  (InputError 'resume' for a directory of another study).
integrator, step, scheme, theta, rtol, atol, method, max_step, dt_output, zeno_tolerance,
  max_events_per_second, force, no_figure: as for simulate() (the ensemble runs the exact
  integrator unless integrator is given).
progress=None: a callable progress(done, total) in trials, called about every 50 ms.
Unknown options raise impactkit.InputError naming them.)doc",
        d.trials, d.trials, d.seed, d.threads, d.trials_per_master, d.pairs, d.sync_tolerance);
  }();
  m.def("montecarlo", &montecarlo, py::arg("system"), montecarlo_doc.c_str());

  static const std::string periodic_doc = [] {
    const analysis::PeriodicOrbitOptions d;
    const analysis::PeriodicGuessSetup g;
    return fmt::format(
        R"doc(periodic(system, *, out=None, period_multiple={}, x0=None, ...) -> StudyResult

A periodic orbit of the stroboscopic map P_k(x) = x by Newton shooting through the impacts, its
impacts, minimum gaps and Floquet multipliers: `impactkit periodic` (docs/periodic.md). The GIL
is released; Ctrl-C raises KeyboardInterrupt between Newton iterations.

Returns a StudyResult: summary (summary.json's dict), x0 (the orbit's state at t = 0 mod T),
guess, period, stable, multipliers (complex, by decreasing modulus), monodromy (DP_k), one
period sampled: t, kind (0 grid, 1 before, 2 after an event), x (n x 2f: q, u), g (n x m); out.
A Newton failure or a grazing orbit raises impactkit.NumericalError.

Options (keywords; the CLI's flags in snake_case, the same defaults and checks):
period_multiple={}: k, the orbit's period is k forcing periods.
x0=None: the initial guess (q_1..q_f, u_1..u_f at t = 0 mod T).
from_run=None: the guess is the master's state after this long a run [s] (whole periods).
transient_periods={}: without x0 / from_run, the master's state after this many periods.
tolerance={:g}: converged when a full Newton step |dx|_inf <= tolerance * max(1, |x|_inf).
max_iterations={}: Newton iterations at most.
grazing_gap_tol={:g}, grazing_velocity_tol={:g}: refuse grazing orbits (docs/periodic.md).
samples={}: samples per forcing period (orbit.csv, the minimum gaps).
out=None: a directory for summary.json, orbit.csv, orbit_events.csv, orbit.png/svg; None: no
  files. no_figure=False: with out, do not run gnuplot.
progress=None: a callable progress(iteration, max_iterations).
Unknown options raise impactkit.InputError naming them.)doc",
        d.map.period_multiple, d.map.period_multiple, g.transient_periods, d.tolerance,
        d.max_iterations, d.grazing_gap_tolerance, d.grazing_velocity_tolerance,
        d.samples_per_period);
  }();
  m.def("periodic", &periodic, py::arg("system"), periodic_doc.c_str());

  static const std::string lyapunov_doc = [] {
    const analysis::LyapunovOptions d;
    const analysis::ObserverExponentOptions ob;
    return fmt::format(
        R"doc(lyapunov(system, *, t_end, out=None, observer=False, ...) -> StudyResult

The master's Lyapunov spectrum through its impacts (QR re-orthonormalisation of the tangent
map; -inf after captures into persistent contact) and, with observer, the observer's error
exponent: `impactkit lyapunov` (docs/tangent.md). The GIL is released; Ctrl-C raises
KeyboardInterrupt and leaves, with out, checkpoint.json, which resume=True continues.

Returns a StudyResult: summary (summary.json), exponents, uncertainty (arrays, 1/s),
observer_exponent (or None), running, windows, histogram (running.csv, windows.csv,
histogram.csv as structured arrays), out.

Options (keywords; the CLI's flags in snake_case, the same defaults and checks):
t_end: the horizon [s] (required).
transient=0: simulated time [s] before the exponents are summed.
exponents={}: how many (the largest first), 1..2f; 0: all.
renormalise={:g}: the re-orthonormalisation interval [s].
windows={}: independent windows for the uncertainty (>= 2).
ft_intervals={}: intervals per finite-time exponent of the histogram; bins={}: its bins.
capture_tol={:g}: after a capture, R_ii <= tol x max R_jj marks exponent i -inf; in (0, 1).
checkpoint_every=0: intervals between checkpoints (0: about 50 over the run).
observer=False: also the observer's error exponent; observer_interval={:g} [s] its grid;
  observer_size={:g}: the error's size after renormalisation (relative), in (0, 1e-2].
montecarlo=None: a finished montecarlo study's directory (with observer).
out=None: the run directory (None: a temporary one, removed); resume=False: continue it.
integrator='exact' (the exact tangent; 'cvode': its cross-check); rtol, atol, method, max_step,
  dt_output, zeno_tolerance, max_events_per_second, force, no_figure: as for simulate().
progress=None: a callable progress(done, total) in intervals (then the observer's segments).
Unknown options raise impactkit.InputError naming them.)doc",
        d.exponents, d.renormalise, d.windows, d.finite_time_intervals, d.histogram_bins,
        d.capture_rank_tolerance, ob.interval, ob.size);
  }();
  m.def("lyapunov", &lyapunov, py::arg("system"), lyapunov_doc.c_str());
  bindProofStudies(m);
  bindSweepStudies(m);
}

}  // namespace impactkit::python
