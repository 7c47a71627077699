#include "impactkit/analysis/accuracy_study.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <iterator>
#include <map>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <utility>

#include "impactkit/analysis/atomic_file.hpp"
#include "impactkit/analysis/gnuplot.hpp"
#include "impactkit/core/engine/master_simulation.hpp"
#include "impactkit/core/engine/slave_simulation.hpp"
#include "provenance.hpp"

namespace impactkit::analysis {
namespace {

using json = nlohmann::json;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

/// The grid samples of one run: times and the master state x = (q_m, u_m) (or V).
struct Trace {
  std::vector<double> t;
  std::vector<Eigen::VectorXd> x;
};

/// Index of the sample nearest to time `t` if it lies within `tol`, or -1.
long findSample(const std::vector<double>& times, double t, double tol) {
  const auto it = std::lower_bound(times.begin(), times.end(), t);
  long best = -1;
  double best_d = tol;
  if (it != times.end() && std::abs(*it - t) <= best_d) {
    best = static_cast<long>(it - times.begin());
    best_d = std::abs(*it - t);
  }
  if (it != times.begin() && std::abs(*std::prev(it) - t) <= best_d)
    best = static_cast<long>(std::prev(it) - times.begin());
  return best;
}

/// How far a run's sample may lie from an output instant: the event-driven integrators sample
/// at the instant itself; the time stepper at its step time nearest to it (within h/2), which
/// is its state at that instant (the O(h) offset is part of its error).
double sampleTolerance(const core::SimulationOptions& o, double base) {
  if (o.integrator.kind != core::IntegratorKind::TimeStep) return base;
  return std::max(base, 0.5 * o.integrator.time_stepping.step + base);
}

struct MasterRun {
  core::SimulationResult result;
  Trace trace;
  double wall_time_s = kNaN;
};

core::SimulationOptions prepared(const core::SimulationOptions& base, const AccuracyRequest& rq) {
  core::SimulationOptions o = base;
  o.dt_output = rq.horizon_dt;
  o.extra_output_times = rq.times;
  return o;
}

MasterRun runMaster(const core::LinearLagrangianSystem& system, const AccuracyRequest& rq,
                    const core::SimulationOptions& options) {
  const auto o = prepared(options, rq);
  MasterRun run;
  for (int r = 0; r < rq.repeats; ++r) {
    Trace trace;
    core::RunHooks hooks;
    hooks.on_sample = [&trace](const core::Sample& s) {
      if (s.kind != core::SampleKind::Grid) return;
      // Two grid samples at one instant (an output instant on an event): keep the last.
      if (!trace.t.empty() && trace.t.back() == s.t) trace.x.pop_back(), trace.t.pop_back();
      Eigen::VectorXd x(s.q_m.size() + s.u_m.size());
      x << s.q_m, s.u_m;
      trace.t.push_back(s.t);
      trace.x.push_back(std::move(x));
    };
    const auto start = std::chrono::steady_clock::now();
    auto result = core::simulateMaster(system, rq.master, rq.t_end, o, hooks);
    const double wall =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (!(wall >= run.wall_time_s)) run.wall_time_s = wall;  // also replaces the initial NaN
    run.result = std::move(result);
    run.trace = std::move(trace);
  }
  return run;
}

struct ObserverRun {
  std::vector<double> t, V;
  double wall_time_s = kNaN;
};

ObserverRun runObserver(const core::LinearLagrangianSystem& system, const AccuracyRequest& rq,
                        const core::SimulationOptions& options) {
  auto o = prepared(options, rq);
  // Only the requested times and t = 0 are needed: a coarse grid keeps the sink cheap.
  o.dt_output = rq.t_end;
  ObserverRun run;
  core::RunHooks hooks;
  hooks.on_sample = [&](const core::Sample& s) {
    if (s.kind != core::SampleKind::Grid) return;
    if (!run.t.empty() && run.t.back() == s.t) run.t.pop_back(), run.V.pop_back();
    run.t.push_back(s.t);
    run.V.push_back(system.incrementalEnergy(s.e, s.v));  // V of eq. 47
  };
  const auto start = std::chrono::steady_clock::now();
  (void)core::simulateObserver(system, rq.master, *rq.slave, rq.t_end, o, {}, hooks);
  run.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return run;
}

/// Event matching (docs/simulation.md): the k-th event of a (contact, kind) pair in the
/// reference is paired with the k-th event of the same pair in the run. Pairing per key, not by
/// position in the log, keeps near-simultaneous events on different contacts (whose order may
/// swap under a perturbation) from mismatching the whole rest of the sequence.
void matchEvents(const core::EventLog& ref, const core::EventLog& run, const AccuracyRequest& rq,
                 AccuracyRow& row) {
  using Key = std::pair<int, int>;
  const auto& re = ref.events();
  const auto& ce = run.events();
  const std::size_t n = std::min<std::size_t>(re.size(), static_cast<std::size_t>(rq.events));
  std::map<Key, std::vector<std::size_t>> by_key;  // run's events per key, in time order
  for (std::size_t j = 0; j < ce.size(); ++j)
    by_key[{ce[j].contact, static_cast<int>(ce[j].kind)}].push_back(j);
  std::map<Key, std::size_t> used;
  std::vector<bool> matched(ce.size(), false);
  row.event_errors.assign(n, kNaN);
  row.event_time_error = n > 0 ? 0.0 : kNaN;
  for (std::size_t k = 0; k < n; ++k) {
    const Key key{re[k].contact, static_cast<int>(re[k].kind)};
    const auto& list = by_key[key];
    std::size_t& u = used[key];
    if (u >= list.size()) {
      ++row.events_missing;
      continue;
    }
    const std::size_t j = list[u++];
    matched[j] = true;
    ++row.events_compared;
    row.event_errors[k] = ce[j].t - re[k].t;
    row.event_time_error = std::max(row.event_time_error, std::abs(row.event_errors[k]));
  }
  if (n == 0) return;
  const double t_last = re[n - 1].t;
  for (std::size_t j = 0; j < ce.size() && ce[j].t < t_last - rq.time_match_tolerance; ++j)
    row.events_extra += matched[j] ? 0 : 1;
}

void compareState(const MasterRun& ref, const MasterRun& run, const AccuracyRequest& rq,
                  const core::SimulationOptions& options, double scale, double agreement_time,
                  AccuracyRow& row) {
  const double tol_ref = rq.time_match_tolerance;
  const double tol = sampleTolerance(options, rq.time_match_tolerance);
  row.state_errors.assign(rq.times.size(), kNaN);
  row.state_error = rq.times.empty() ? kNaN : 0.0;
  for (std::size_t i = 0; i < rq.times.size(); ++i) {
    const long a = findSample(ref.trace.t, rq.times[i], tol_ref);
    const long b = findSample(run.trace.t, rq.times[i], tol);
    if (a < 0 || b < 0) {
      row.state_error = kNaN;  // a requested time was not sampled: say so, do not hide it
      continue;
    }
    row.state_errors[i] =
        (run.trace.x[static_cast<std::size_t>(b)] - ref.trace.x[static_cast<std::size_t>(a)])
            .lpNorm<Eigen::Infinity>();
    if (!std::isnan(row.state_error))
      row.state_error = std::max(row.state_error, row.state_errors[i]);
  }
  // The horizon grid: the first reference grid time at which the run has parted.
  double best_dt = std::numeric_limits<double>::infinity();
  for (std::size_t a = 0; a < ref.trace.t.size(); ++a) {
    const long b = findSample(run.trace.t, ref.trace.t[a], tol);
    if (b < 0) continue;
    const double d =
        (run.trace.x[static_cast<std::size_t>(b)] - ref.trace.x[a]).lpNorm<Eigen::Infinity>() /
        scale;
    if (std::abs(ref.trace.t[a] - agreement_time) < best_dt) {
      best_dt = std::abs(ref.trace.t[a] - agreement_time);
      row.agreement = d;
    }
    if (std::isnan(row.parts_at) && d > rq.horizon_threshold) row.parts_at = ref.trace.t[a];
  }
}

void compareV(const ObserverRun& ref, const ObserverRun& run, const AccuracyRequest& rq,
              const core::SimulationOptions& options, double V0, AccuracyRow& row) {
  row.V_errors.assign(rq.times.size(), kNaN);
  row.V_error = rq.times.empty() ? kNaN : 0.0;
  for (std::size_t i = 0; i < rq.times.size(); ++i) {
    const long a = findSample(ref.t, rq.times[i], rq.time_match_tolerance);
    const long b =
        findSample(run.t, rq.times[i], sampleTolerance(options, rq.time_match_tolerance));
    if (a < 0 || b < 0) {
      row.V_error = kNaN;
      continue;
    }
    row.V_errors[i] =
        std::abs(run.V[static_cast<std::size_t>(b)] - ref.V[static_cast<std::size_t>(a)]) / V0;
    if (!std::isnan(row.V_error)) row.V_error = std::max(row.V_error, row.V_errors[i]);
  }
}

std::string errorStatus(const std::exception& e) {
  std::string what = e.what();
  std::replace(what.begin(), what.end(), '\n', ' ');
  return "error: " + what;
}

}  // namespace

void validateAccuracyRequest(const AccuracyRequest& rq) {
  auto positive = [](double v, const char* field) {
    if (!std::isfinite(v) || !(v > 0.0))
      throw laws::InputError(field, "must be a finite number > 0");
  };
  positive(rq.t_end, "accuracy.t_end");
  if (rq.events < 1)
    throw laws::InputError("accuracy.events", fmt::format("{} (must be >= 1)", rq.events));
  for (double t : rq.times) {
    if (!std::isfinite(t) || !(t > 0.0) || t > rq.t_end)
      throw laws::InputError("accuracy.times",
                             fmt::format("{} is outside (0, t_end = {}]", t, rq.t_end));
  }
  positive(rq.horizon_dt, "accuracy.horizon_dt");
  if (!std::isfinite(rq.horizon_threshold) || !(rq.horizon_threshold > 0.0) ||
      rq.horizon_threshold > 1.0) {
    // A difference above the state scale itself is no longer "parted from the reference".
    throw laws::InputError("accuracy.horizon_threshold",
                           fmt::format("{:g} (must be in (0, 1]: a fraction of the state scale)",
                                       rq.horizon_threshold));
  }
  positive(rq.agreement_time, "accuracy.agreement_time");
  positive(rq.agreement_tolerance, "accuracy.agreement_tolerance");
  if (!std::isfinite(rq.time_match_tolerance) || rq.time_match_tolerance < 0.0)
    throw laws::InputError("accuracy.time_match_tolerance", "must be finite and >= 0");
  if (rq.repeats < 1)
    throw laws::InputError("accuracy.repeats", fmt::format("{} (must be >= 1)", rq.repeats));
  if (rq.configurations.empty()) throw laws::InputError("accuracy.configurations", "none given");
}

std::vector<AccuracyConfiguration> accuracySweep(const std::vector<double>& rtols,
                                                 const std::vector<double>& steps,
                                                 const core::SimulationOptions& base,
                                                 double atol_factor) {
  for (const auto& [list, field] :
       {std::pair{&rtols, "accuracy.rtols"}, std::pair{&steps, "accuracy.steps"}}) {
    for (double v : *list) {
      if (!std::isfinite(v) || !(v > 0.0))
        throw laws::InputError(field, fmt::format("{} is not a finite number > 0", v));
    }
  }
  if (rtols.empty() && steps.empty())
    throw laws::InputError("accuracy.rtols, accuracy.steps", "no configuration left");
  if (!std::isfinite(atol_factor) || !(atol_factor > 0.0))
    throw laws::InputError("accuracy.atol_factor", "must be a finite number > 0");
  std::vector<AccuracyConfiguration> configs;
  for (double rtol : rtols) {
    AccuracyConfiguration c{fmt::format("cvode rtol={:.0e}", rtol), "cvode", base};
    c.options.integrator.kind = core::IntegratorKind::Cvode;
    c.options.integrator.rtol = rtol;
    c.options.integrator.atol = rtol * atol_factor;
    configs.push_back(std::move(c));
  }
  for (const auto scheme :
       {core::TimeSteppingScheme::VPreserving, core::TimeSteppingScheme::MoreauJean}) {
    for (double h : steps) {
      AccuracyConfiguration c{fmt::format("timestep {} h={:.0e}", core::toString(scheme), h),
                              "timestep " + core::toString(scheme), base};
      c.options.integrator.kind = core::IntegratorKind::TimeStep;
      c.options.integrator.time_stepping.scheme = scheme;
      c.options.integrator.time_stepping.step = h;
      configs.push_back(std::move(c));
    }
  }
  return configs;
}

AccuracyResult runAccuracyStudy(const core::LinearLagrangianSystem& system,
                                const AccuracyRequest& request) {
  validateAccuracyRequest(request);
  AccuracyRequest rq = request;
  std::sort(rq.times.begin(), rq.times.end());
  rq.times.erase(std::unique(rq.times.begin(), rq.times.end()), rq.times.end());

  AccuracyResult out;
  out.times = rq.times;
  out.agreement_time_used = std::min(rq.agreement_time, rq.t_end);

  // The reference: without it there is no study, so its failure propagates.
  const MasterRun ref = runMaster(system, rq, rq.reference.options);
  for (const auto& x : ref.trace.x)
    out.state_scale = std::max(out.state_scale, x.lpNorm<Eigen::Infinity>());
  if (!(out.state_scale > 0.0)) out.state_scale = 1.0;  // a master at rest: absolute errors
  std::optional<ObserverRun> ref_obs;
  if (rq.slave) {
    ref_obs = runObserver(system, rq, rq.reference.options);
    out.V0 = ref_obs->V.empty() ? kNaN : ref_obs->V.front();
  }
  const double V_scale = out.V0 > 0.0 ? out.V0 : 1.0;

  auto evaluate = [&](const AccuracyConfiguration& c, const MasterRun& run,
                      const ObserverRun* obs) {
    AccuracyRow row;
    row.label = c.label;
    row.family = c.family;
    row.options = c.options;
    row.wall_time_s = run.wall_time_s;
    row.cvode = run.result.cvode;
    row.master_events = run.result.log.size();
    matchEvents(ref.result.log, run.result.log, rq, row);
    compareState(ref, run, rq, c.options, out.state_scale, out.agreement_time_used, row);
    if (obs && ref_obs) {
      row.observer_wall_time_s = obs->wall_time_s;
      compareV(*ref_obs, *obs, rq, c.options, V_scale, row);
    }
    return row;
  };

  out.reference = evaluate(rq.reference, ref, ref_obs ? &*ref_obs : nullptr);
  out.reference.is_reference = true;
  if (rq.on_row) rq.on_row(out.reference);

  for (const auto& c : rq.configurations) {
    AccuracyRow row;
    try {
      const MasterRun run = runMaster(system, rq, c.options);
      std::optional<ObserverRun> obs;
      if (rq.slave) obs = runObserver(system, rq, c.options);
      row = evaluate(c, run, obs ? &*obs : nullptr);
    } catch (const std::exception& e) {
      row = AccuracyRow{};
      row.label = c.label;
      row.family = c.family;
      row.options = c.options;
      row.status = errorStatus(e);
    }
    if (rq.on_row) rq.on_row(row);
    out.rows.push_back(std::move(row));
  }

  // The horizon: the tightest successful CVODE run (it agrees best with the reference before
  // the chaos separates them); without one, the run closest to the reference at agreement_time.
  const AccuracyRow* h = nullptr;
  for (const auto& r : out.rows) {
    if (r.status != "ok" || r.options.integrator.kind != core::IntegratorKind::Cvode) continue;
    if (!h || r.options.integrator.rtol < h->options.integrator.rtol) h = &r;
  }
  if (!h) {
    for (const auto& r : out.rows) {
      if (r.status == "ok" && !std::isnan(r.agreement) && (!h || r.agreement < h->agreement))
        h = &r;
    }
  }
  if (h) {
    out.horizon_label = h->label;
    out.horizon = h->parts_at;
    out.horizon_agreement = h->agreement;
    out.horizon_agrees_at_agreement_time = h->agreement <= rq.agreement_tolerance;
  }
  return out;
}

namespace {

std::string num(double v) {
  return std::isnan(v) ? "nan" : fmt::format("{:.6g}", v);
}

std::string csvQuote(const std::string& s) {
  if (s.find_first_of(",\"") == std::string::npos) return s;
  std::string q = "\"";
  for (char c : s) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

bool isTimeStep(const AccuracyRow& r) {
  return r.options.integrator.kind == core::IntegratorKind::TimeStep;
}

json rowJson(const AccuracyRow& r) {
  const auto& ig = r.options.integrator;
  json j;
  j["label"] = r.label;
  j["family"] = r.family;
  j["integrator"] = core::toString(ig.kind);
  if (ig.kind == core::IntegratorKind::Cvode) {
    j["rtol"] = ig.rtol;
    j["atol"] = ig.atol;
  }
  if (isTimeStep(r)) {
    j["scheme"] = core::toString(ig.time_stepping.scheme);
    j["step"] = ig.time_stepping.step;
  }
  j["status"] = r.status;
  j["reference"] = r.is_reference;
  j["wall_time_s"] = r.wall_time_s;
  j["observer_wall_time_s"] = r.observer_wall_time_s;
  j["events_compared"] = r.events_compared;
  j["events_missing"] = r.events_missing;
  j["events_extra"] = r.events_extra;
  j["event_time_error"] = r.event_time_error;
  j["event_errors"] = r.event_errors;  // NaN -> null
  j["state_error"] = r.state_error;
  j["state_errors"] = r.state_errors;
  j["V_error"] = r.V_error;
  j["V_errors"] = r.V_errors;
  j["agreement"] = r.agreement;
  j["parts_at"] = r.parts_at;
  j["master_events"] = r.master_events;
  j["cvode"] = {{"steps", r.cvode.steps},
                {"rhs_evaluations", r.cvode.rhs_evaluations},
                {"root_evaluations", r.cvode.root_evaluations},
                {"jacobian_evaluations", r.cvode.jacobian_evaluations},
                {"reinitialisations", r.cvode.reinitialisations}};
  return j;
}

}  // namespace

std::string accuracyCsv(const AccuracyResult& result) {
  std::string csv =
      "label,family,integrator,rtol,atol,scheme,step,status,wall_time_s,observer_wall_time_s,"
      "events_compared,events_missing,events_extra,event_time_error,state_error,V_error,"
      "agreement,parts_at,master_events,cvode_steps,rhs_evaluations,root_evaluations,"
      "jacobian_evaluations\n";
  auto line = [&](const AccuracyRow& r) {
    const auto& ig = r.options.integrator;
    const bool cv = ig.kind == core::IntegratorKind::Cvode;
    csv += fmt::format(
        "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}\n", csvQuote(r.label),
        csvQuote(r.family), core::toString(ig.kind), cv ? num(ig.rtol) : "", cv ? num(ig.atol) : "",
        isTimeStep(r) ? core::toString(ig.time_stepping.scheme) : "",
        isTimeStep(r) ? num(ig.time_stepping.step) : "", csvQuote(r.status), num(r.wall_time_s),
        num(r.observer_wall_time_s), r.events_compared, r.events_missing, r.events_extra,
        num(r.event_time_error), num(r.state_error), num(r.V_error), num(r.agreement),
        num(r.parts_at), r.master_events, r.cvode.steps, r.cvode.rhs_evaluations,
        r.cvode.root_evaluations, r.cvode.jacobian_evaluations);
  };
  line(result.reference);
  for (const auto& r : result.rows) line(r);
  return csv;
}

std::vector<std::string> accuracyStudyFiles() {
  std::vector<std::string> files{"accuracy.csv", "accuracy.md", "accuracy.dat", "summary.json"};
  for (auto& f : figureFiles("accuracy")) files.push_back(std::move(f));
  return files;
}

void writeAccuracyStudy(const std::filesystem::path& dir,
                        const core::LinearLagrangianSystem& system, const AccuracyRequest& rq,
                        const AccuracyResult& result, const std::string& system_label,
                        const std::string& command_line, double wall_time_s, bool figure) {
  writeFileAtomically(dir / "accuracy.csv", accuracyCsv(result));

  // summary.json: {"results", "run"} as the other commands write it.
  json results;
  results["system"] = system_label;
  results["dofs"] = system.dofs();
  results["t_end"] = rq.t_end;
  results["events"] = rq.events;
  results["times"] = result.times;
  results["state_scale"] = result.state_scale;
  results["V0"] = result.V0;
  results["horizon"] = {{"configuration", result.horizon_label},
                        {"parts_at", result.horizon},
                        {"threshold", rq.horizon_threshold},
                        {"grid_dt", rq.horizon_dt},
                        {"agreement_time", result.agreement_time_used},
                        {"agreement", result.horizon_agreement},
                        {"agreement_tolerance", rq.agreement_tolerance},
                        {"agrees", result.horizon_agrees_at_agreement_time}};
  results["reference"] = rowJson(result.reference);
  json rows = json::array();
  for (const auto& r : result.rows) rows.push_back(rowJson(r));
  results["configurations"] = rows;
  json run;
  run["wall_time_s"] = wall_time_s;
  run["repeats"] = rq.repeats;
  addProvenance(run, command_line);
  writeFileAtomically(dir / "summary.json",
                      json{{"results", results}, {"run", run}}.dump(2) + "\n");

  // accuracy.md
  std::string md = "# Accuracy study: work precision against the exact flow\n\n";
  md += fmt::format(
      "System `{}`, horizon {} s, reference `{}`. Command: `{}`\n\n"
      "Errors: event times = max |t_k - t_k,ref| over the reference's first {} master events "
      "(matched per (contact, kind), missing/extra counted); state = max over t in {{{}}} of "
      "|x(t) - x_ref(t)|_inf, x = (q_m, u_m), state scale {:.4g}; V = max |V(t) - V_ref(t)| / "
      "V_ref(0) at the same times{}; parts at = first t on a {} s grid where |x - x_ref|_inf > "
      "{:g} x state scale. Wall time: the master run.\n\n",
      system_label, rq.t_end, result.reference.label, command_line, rq.events,
      fmt::join(result.times, ", "), result.state_scale,
      std::isnan(result.V0) ? " (no slave: not measured)"
                            : fmt::format(" (V_ref(0) = {:.4g})", result.V0),
      rq.horizon_dt, rq.horizon_threshold);
  md +=
      "| configuration | status | wall [s] | event-time error | events (missing/extra) | state "
      "error | V error | parts at [s] | steps |\n|---|---|---|---|---|---|---|---|---|\n";
  auto mdLine = [&](const AccuracyRow& r) {
    md +=
        fmt::format("| {} | {} | {} | {} | {} ({}/{}) | {} | {} | {} | {} |\n", r.label, r.status,
                    num(r.wall_time_s), num(r.event_time_error), r.events_compared,
                    r.events_missing, r.events_extra, num(r.state_error), num(r.V_error),
                    std::isnan(r.parts_at) ? std::string("never") : num(r.parts_at), r.cvode.steps);
  };
  mdLine(result.reference);
  for (const auto& r : result.rows) mdLine(r);
  if (result.horizon_label.empty()) {
    md += "\n**Horizon**: no configuration ran, none found.\n";
  } else {
    md += fmt::format(
        "\n**Horizon of meaningful comparison**: `{}` {} the reference at t = {} s "
        "(|x - x_ref|_inf / scale = {:.3g}, tolerance {:g}) and parts from it (> {:g} x state "
        "scale) {}.\n",
        result.horizon_label,
        result.horizon_agrees_at_agreement_time ? "agrees with" : "does NOT agree with",
        result.agreement_time_used, result.horizon_agreement, rq.agreement_tolerance,
        rq.horizon_threshold,
        std::isnan(result.horizon) ? fmt::format("nowhere up to t_end = {} s", rq.t_end)
                                   : fmt::format("at t = {} s", result.horizon));
    md +=
        "Errors at later times measure the chaos of the master, not the integrator "
        "(docs/simulation.md, \"Accuracy study\").\n";
  }
  writeFileAtomically(dir / "accuracy.md", md);
  if (!figure) return;

  // The work-precision plot: one series per family, event-time and state error vs wall time.
  std::map<std::string, std::vector<const AccuracyRow*>> families;
  std::vector<std::string> order;
  for (const auto& r : result.rows) {
    if (r.status != "ok" || !(r.wall_time_s > 0.0)) continue;
    if (!families.contains(r.family)) order.push_back(r.family);
    families[r.family].push_back(&r);
  }
  // Errors at round-off (0 in a exact-vs-exact comparison) are drawn at this floor.
  constexpr double kFloor = 1e-16;
  std::string data;
  for (const auto& f : order) {
    data += fmt::format("# {}\n", f);
    for (const auto* r : families[f]) {
      data += fmt::format(
          "{} {} {}\n", r->wall_time_s,
          std::isnan(r->event_time_error) ? "NaN" : num(std::max(r->event_time_error, kFloor)),
          std::isnan(r->state_error) ? "NaN" : num(std::max(r->state_error, kFloor)));
    }
    data += "\n\n";
  }
  writeFileAtomically(dir / "accuracy.dat", data);
  std::string script;
  for (const char* term : {"pngcairo size 1000,450", "svg size 1000,450"}) {
    const std::string ext = std::string(term).rfind("png", 0) == 0 ? "png" : "svg";
    script +=
        fmt::format("set terminal {}\nset output 'accuracy.{}'\nset encoding utf8\n", term, ext);
    // The system's name is user text: a single-quoted literal, noenhanced.
    script += "set multiplot layout 1,2 title " +
              gnuplotString(system.name() + ": work precision against the exact flow") +
              " noenhanced\n";
    script +=
        "set logscale xy\nset format x '10^{%L}'\nset format y '10^{%L}'\nset xlabel 'wall time "
        "of the master run [s]'\nset key bottom left\nset grid\n";
    if (result.reference.wall_time_s > 0.0 && !order.empty()) {
      // Widen the x range to the reference's wall time, which is drawn as a vertical line.
      double lo = result.reference.wall_time_s, hi = lo;
      for (const auto& [f, rows] : families) {
        for (const auto* r : rows)
          lo = std::min(lo, r->wall_time_s), hi = std::max(hi, r->wall_time_s);
      }
      script += fmt::format("set xrange [{}:{}]\n", lo / 2.0, hi * 2.0);
    }
    if (result.reference.wall_time_s > 0.0) {
      // The reference's own cost, for comparison (its error against itself is zero).
      script += fmt::format(
          "set arrow 1 from {0}, graph 0 to {0}, graph 1 nohead dashtype 2 lc rgb 'gray40'\n"
          "set label 2 'exact' at {0}, graph 0.95 offset 0.5,0 tc rgb 'gray40'\n",
          result.reference.wall_time_s);
    }
    for (const auto& [col, title] : std::vector<std::pair<int, std::string>>{
             {2, fmt::format("first {} event times: max error [s]", rq.events)},
             {3, "state at the comparison times: max error"}}) {
      script += fmt::format("set title {} noenhanced\n", gnuplotString(title));
      // A family is drawn in a panel when it has a number there: a run without events (a short
      // t_end) has no event-time error at all, and gnuplot refuses a plot of NaN only.
      const bool event_panel = col == 2;  // (a structured binding: clang 14 cannot capture it)
      auto value = [event_panel](const AccuracyRow& r) {
        return event_panel ? r.event_time_error : r.state_error;
      };
      std::vector<std::size_t> drawn;
      for (std::size_t i = 0; i < order.size(); ++i) {
        const auto& rows = families[order[i]];
        if (std::any_of(rows.begin(), rows.end(),
                        [&](const AccuracyRow* r) { return std::isfinite(value(*r)); }))
          drawn.push_back(i);
      }
      if (drawn.empty()) {
        const char* why = order.empty() ? "no configuration ran"
                          : col == 2    ? "no event in the compared runs"
                                        : "no finite error";
        script += fmt::format(
            "unset logscale y\nunset ytics\nset yrange [0:1]\nset label 1 '{}' at graph 0.25, 0.5\n"
            "plot 2 notitle\nunset label 1\nset ytics\nset logscale y\nset autoscale y\n",
            why);
        continue;
      }
      script += "plot ";
      for (std::size_t k = 0; k < drawn.size(); ++k) {
        script += fmt::format(
            "{}'accuracy.dat' index {} using 1:{} with linespoints pt 7 title {} noenhanced",
            k ? ", " : "", drawn[k], col, gnuplotString(order[drawn[k]]));
      }
      script += "\n";
    }
    script += "unset multiplot\n";
  }
  runGnuplot(dir, "accuracy", script);
}

}  // namespace impactkit::analysis
