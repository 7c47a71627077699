#include "impactkit/analysis/lyapunov_study.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <memory>
#include <sstream>

#include "impactkit/analysis/atomic_file.hpp"
#include "impactkit/analysis/gnuplot.hpp"
#include "impactkit/core/io/io_error.hpp"
#include "impactkit/core/io/system_file.hpp"
#include "impactkit/laws/errors.hpp"
#include "provenance.hpp"

namespace impactkit::analysis {

namespace {

using json = nlohmann::json;
using ojson = nlohmann::ordered_json;

/// core::TangentPropagator as the spectrum's TangentStepper.
class PropagatorStepper : public TangentStepper {
 public:
  PropagatorStepper(const core::LinearLagrangianSystem& system, const core::TangentOptions& o,
                    const Eigen::VectorXd& x, double t)
      : system_(system), options_(o) {
    restart(x, t);
  }
  void restart(const Eigen::VectorXd& x, double t) {
    p_ = std::make_unique<core::TangentPropagator>(system_, x, t, options_);
  }
  [[nodiscard]] int dimension() const override { return 2 * system_.dofs(); }
  [[nodiscard]] double time() const override { return p_->time(); }
  TangentAdvance advance(double t_next, Eigen::MatrixXd& Q) override {
    p_->advanceTo(t_next, Q);
    const core::TangentStep& s = p_->lastStep();
    TangentAdvance a;
    a.events = s.events.size();
    a.capture = s.captured;
    a.log_det_saltation = s.sum_log_abs_det_S;
    a.trace_integral = s.trace_integral;
    return a;
  }
  [[nodiscard]] const core::TangentPropagator& propagator() const { return *p_; }

 private:
  const core::LinearLagrangianSystem& system_;
  core::TangentOptions options_;
  std::unique_ptr<core::TangentPropagator> p_;
};

json number(double x) {
  if (std::isfinite(x)) return x;
  if (std::isnan(x)) return nullptr;
  return x > 0 ? "inf" : "-inf";
}

json numbers(const Eigen::VectorXd& v) {
  json a = json::array();
  for (Eigen::Index i = 0; i < v.size(); ++i) a.push_back(number(v(i)));
  return a;
}

json numbers(const std::vector<double>& v) {
  json a = json::array();
  for (double x : v) a.push_back(number(x));
  return a;
}

// The observer's progress in a checkpoint: doubles in shortest round-trip form, the non-finite
// ones (windows not begun: NaN; no segment yet: smallest growth +inf) as "nan", "inf", "-inf".
ojson exactNumber(double x) {
  if (std::isfinite(x)) return x;
  return std::isnan(x) ? "nan" : (x > 0 ? "inf" : "-inf");
}

double exactNumberFrom(const ojson& v) {
  if (v.is_number()) return v.get<double>();
  const std::string t = v.get<std::string>();
  if (t == "nan") return std::numeric_limits<double>::quiet_NaN();
  if (t == "inf") return std::numeric_limits<double>::infinity();
  if (t == "-inf") return -std::numeric_limits<double>::infinity();
  throw laws::InputError("lyapunov.resume", "checkpoint: '" + t + "' is not a number");
}

ojson exactNumbers(const std::vector<double>& v) {
  ojson a = ojson::array();
  for (double x : v) a.push_back(exactNumber(x));
  return a;
}

std::vector<double> exactNumbersFrom(const ojson& a) {
  std::vector<double> v;
  for (const auto& x : a) v.push_back(exactNumberFrom(x));
  return v;
}

ojson progressJson(const ObserverExponentProgress& p) {
  ojson j;
  j["next_segment"] = p.next_segment;
  j["e_hat"] = exactNumbers(std::vector<double>(p.e_hat.data(), p.e_hat.data() + p.e_hat.size()));
  j["total"] = exactNumber(p.total);
  j["summed_time"] = exactNumber(p.summed_time);
  j["segments"] = p.segments;
  j["window_sums"] = exactNumbers(p.window_sums);
  j["window_start"] = exactNumbers(p.window_start);
  j["window_end"] = exactNumbers(p.window_end);
  j["smallest_growth"] = exactNumber(p.smallest_growth);
  j["longest_segment"] = exactNumber(p.longest_segment);
  return j;
}

ObserverExponentProgress progressFrom(const ojson& j, const std::filesystem::path& file) {
  ObserverExponentProgress p;
  try {
    p.next_segment = j.at("next_segment").get<std::size_t>();
    const std::vector<double> e = exactNumbersFrom(j.at("e_hat"));
    p.e_hat = Eigen::Map<const Eigen::VectorXd>(e.data(), static_cast<Eigen::Index>(e.size()));
    p.total = exactNumberFrom(j.at("total"));
    p.summed_time = exactNumberFrom(j.at("summed_time"));
    p.segments = j.at("segments").get<std::size_t>();
    p.window_sums = exactNumbersFrom(j.at("window_sums"));
    p.window_start = exactNumbersFrom(j.at("window_start"));
    p.window_end = exactNumbersFrom(j.at("window_end"));
    p.smallest_growth = exactNumberFrom(j.at("smallest_growth"));
    p.longest_segment = exactNumberFrom(j.at("longest_segment"));
  } catch (const ojson::exception&) {
    throw laws::InputError("lyapunov.resume",
                           fmt::format("{}: the observer's progress is incomplete", file.string()));
  }
  return p;
}

std::string csvNumber(double x) {
  if (std::isfinite(x)) return fmt::format("{:.17g}", x);
  return std::isnan(x) ? "nan" : (x > 0 ? "inf" : "-inf");
}

std::string contentHash(const core::SystemDescription& d) {
  const std::string text = core::formatSystemFile(d);
  std::uint64_t h = 0xcbf29ce484222325ULL;  // FNV-1a 64
  for (unsigned char c : text) {
    h ^= c;
    h *= 0x100000001b3ULL;
  }
  return fmt::format("fnv1a64:{:016x}", h);
}

/// What makes two runs the same run: compared key by key on --resume.
ojson fingerprint(const core::LinearLagrangianSystem& system, const core::InitialState& master,
                  const LyapunovStudyOptions& o, int checkpoint_every) {
  ojson f;
  f["system"] = system.name();
  f["system-content-hash"] = contentHash(system.description());
  f["master.q0"] = std::vector<double>(master.q0.data(), master.q0.data() + master.q0.size());
  f["master.u0"] = std::vector<double>(master.u0.data(), master.u0.data() + master.u0.size());
  const auto& s = o.spectrum;
  f["t-end"] = s.t_end;
  f["transient"] = s.transient;
  f["exponents"] = s.exponents;
  f["renormalise"] = s.renormalise;
  f["windows"] = s.windows;
  f["finite-time-intervals"] = s.finite_time_intervals;
  f["histogram-bins"] = s.histogram_bins;
  f["capture-rank-tol"] = s.capture_rank_tolerance;
  f["checkpoint-every"] = checkpoint_every;
  const auto& sim = o.tangent.simulation;
  f["integrator"] = core::toString(sim.integrator.kind);
  f["rtol"] = sim.integrator.rtol;
  f["atol"] = sim.integrator.atol;
  f["max-step"] = sim.integrator.max_step;
  f["gap-tol"] = sim.gap_tolerance;
  f["contact-velocity-tol"] = sim.contact_velocity_tolerance;
  f["zeno-velocity-tol"] = sim.zeno_velocity_tolerance;
  f["force-tol"] = sim.force_tolerance;
  f["max-events-per-second"] = sim.max_events_per_second;
  f["grazing-tol"] = o.tangent.grazing_tolerance;
  f["degeneracy-tol"] = o.tangent.degeneracy_tolerance;
  f["observer"] = o.observer;
  if (o.observer) {
    f["observer-interval"] = o.observer_options.interval;
    f["observer-size"] = o.observer_options.size;
  }
  return f;
}

void checkFingerprint(const ojson& here, const ojson& there, const std::filesystem::path& file) {
  auto text = [](const ojson* v) { return v ? v->dump() : "(absent)"; };
  auto differs = [&](const std::string& key, const ojson* a, const ojson* b) {
    return laws::InputError("lyapunov.resume",
                            fmt::format("{} is another run's checkpoint: {} is {} there, {} here",
                                        file.string(), key, text(a), text(b)));
  };
  for (const auto& [key, value] : here.items()) {
    const auto it = there.find(key);
    if (it == there.end()) throw differs(key, nullptr, &value);
    if (*it != value) throw differs(key, &*it, &value);
  }
  for (const auto& [key, value] : there.items())
    if (!here.contains(key)) throw differs(key, &value, nullptr);
}

json readMonteCarloRates(const std::filesystem::path& dir) {
  const auto path = dir / "summary.json";
  std::ifstream in(path);
  if (!in) {
    throw laws::InputError("lyapunov.montecarlo",
                           fmt::format("{}: no montecarlo summary.json there", path.string()));
  }
  json s;
  try {
    s = json::parse(in);
  } catch (const json::exception&) {
    throw laws::InputError("lyapunov.montecarlo", fmt::format("{}: not JSON", path.string()));
  }
  const auto results = s.find("results");
  if (results == s.end() || !results->contains("rate_quantiles") ||
      !(*results)["rate_quantiles"].is_object()) {
    throw laws::InputError(
        "lyapunov.montecarlo",
        fmt::format("{}: not a montecarlo summary (no results.rate_quantiles)", path.string()));
  }
  json out;
  out["summary"] = path.string();
  out["V_rate_quantiles"] = (*results)["rate_quantiles"];
  // The error exponent each V rate corresponds to: -rate / 2 (V ~ |e|^2).
  json e = json::object();
  for (const auto& [p, v] : (*results)["rate_quantiles"].items())
    e[p] = v.is_number() ? json(-0.5 * v.get<double>()) : json(nullptr);
  out["error_exponent_quantiles"] = e;
  if (results->contains("t_end")) out["t_end"] = (*results)["t_end"];
  if (s.contains("run") && s["run"].contains("command_line"))
    out["command_line"] = s["run"]["command_line"];
  return out;
}

std::string runningHeader(int k) {
  std::string h = "t";
  for (int i = 1; i <= k; ++i) h += fmt::format(",lambda_{}", i);
  return h + ",events\n";
}

std::string runningLine(const LyapunovRunning& r) {
  std::string l = csvNumber(r.t);
  for (Eigen::Index i = 0; i < r.estimates.size(); ++i) {
    l += ',';
    l += csvNumber(r.estimates(i));
  }
  return l + fmt::format(",{}\n", r.events);
}

/// The first `lines` data lines of running.csv (a resumed run continues after them).
std::string runningPrefix(const std::filesystem::path& path, std::size_t lines, int k) {
  std::ifstream in(path);
  std::string out = runningHeader(k), line;
  if (!in || !std::getline(in, line)) {
    if (lines == 0) return out;
    throw laws::InputError("lyapunov.resume",
                           fmt::format("{} is missing or empty; the checkpoint counts {} lines",
                                       path.string(), lines));
  }
  std::size_t n = 0;
  while (n < lines && std::getline(in, line)) {
    out += line + "\n";
    ++n;
  }
  if (n < lines) {
    throw laws::InputError(
        "lyapunov.resume",
        fmt::format("{} has {} lines; the checkpoint counts {}", path.string(), n, lines));
  }
  return out;
}

std::string figureScript(const LyapunovResult& r, const std::string& title, bool observer,
                         double observer_exponent) {
  const int k = static_cast<int>(r.exponents.size());
  const int curves = std::min(k, 8);
  std::string body;
  body += "set datafile separator ','\nset key outside right top noenhanced\n";
  body += "set multiplot layout 2,1 title " + gnuplotString(title) + " noenhanced\n";
  body += "set title 'Running estimates of the Lyapunov exponents' noenhanced\n";
  body += "set xlabel 't (s)'\nset ylabel 'lambda_i (1/s)' noenhanced\nset grid\n";
  std::string plot = "plot ";
  for (int i = 0; i < curves; ++i) {
    if (i) plot += ", ";
    const auto iu = static_cast<std::size_t>(i);
    // A lost exponent has no curve (its running estimate is -inf): the key says so.
    const std::string name =
        r.killed[iu] ? fmt::format("lambda_{} = -inf (capture, t = {:g})", i + 1, r.killed_at[iu])
                     : fmt::format("lambda_{}", i + 1);
    plot += fmt::format("'running.csv' using 1:{} with lines lw 1.5 title {}", i + 2,
                        gnuplotString(name));
  }
  if (observer && std::isfinite(observer_exponent)) {
    plot += fmt::format(
        ", {:.17g} with lines dt 2 lw 2 lc rgb 'black' title 'observer error "
        "exponent'",
        observer_exponent);
  }
  body += plot + "\n";
  body += fmt::format(
      "set title 'Finite-time largest exponent over {:g} s blocks ({} blocks)' noenhanced\n",
      r.finite_time_duration, r.finite_time.size());
  body += "set xlabel 'lambda_1 over a block (1/s)' noenhanced\nset ylabel 'blocks'\n";
  body += "set style fill solid 0.5\nunset key\nset yrange [0:*]\n";
  if (r.finite_time.empty()) {
    body +=
        "set label 1 'no finite-time exponents (every block lost its direction)' at graph "
        "0.2,0.5\nplot [0:1] 0 notitle\nunset label 1\n";
  } else {
    body += "plot 'histogram.csv' using (($1+$2)/2):3:($2-$1) with boxes notitle\n";
  }
  body += "unset multiplot\n";
  std::string script;
  script += "set terminal pngcairo size 1000,800 font 'Sans,10'\nset output 'figure.png'\n" + body;
  script +=
      "set terminal svg size 1000,800 dynamic font 'Sans,10'\nset output 'figure.svg'\n" + body;
  script += "set output\n";
  return script;
}

}  // namespace

json spectrumJson(const LyapunovResult& r) {
  json s;
  s["exponents"] = numbers(r.exponents);
  s["uncertainty"] = numbers(r.uncertainty);
  json killed = json::array();
  for (std::size_t i = 0; i < r.killed.size(); ++i)
    killed.push_back(r.killed[i] ? json(r.killed_at[i]) : json(nullptr));
  s["minus_infinity_since"] = killed;
  s["sum"] = number(r.sum);
  s["kaplan_yorke_dimension"] = r.kaplan_yorke;
  s["liouville_sum"] = number(r.liouville_sum);
  s["trace_integral"] = r.trace_integral;
  s["sum_log_abs_det_saltation"] = number(r.sum_log_det_saltation);
  s["events"] = r.events;
  s["events_summed"] = r.summed_events;
  s["captures"] = r.captures;
  json w;
  w["start"] = numbers(r.window_start);
  w["end"] = numbers(r.window_end);
  json est = json::array();
  for (Eigen::Index j = 0; j < r.windows.cols(); ++j) est.push_back(numbers(r.windows.col(j)));
  w["estimates"] = est;
  s["windows"] = w;
  json ft;
  ft["block_duration"] = r.finite_time_duration;
  ft["blocks"] = r.finite_time.size() + r.finite_time_minus_inf;
  ft["blocks_minus_infinity"] = r.finite_time_minus_inf;
  ft["histogram_edges"] = r.histogram_edges;
  ft["histogram_counts"] = r.histogram_counts;
  if (!r.finite_time.empty()) {
    double mean = 0.0;
    for (double x : r.finite_time) mean += x;
    mean /= static_cast<double>(r.finite_time.size());
    double var = 0.0;
    for (double x : r.finite_time) var += (x - mean) * (x - mean);
    ft["mean"] = mean;
    ft["std"] = r.finite_time.size() > 1
                    ? json(std::sqrt(var / static_cast<double>(r.finite_time.size() - 1)))
                    : json(nullptr);
  }
  s["finite_time_largest"] = ft;
  return s;
}

LyapunovStudyOutcome runLyapunovStudy(const core::LinearLagrangianSystem& system,
                                      const core::InitialState& master,
                                      const LyapunovStudyOptions& o) {
  const int n = 2 * system.dofs();
  LyapunovSpectrum spectrum(o.spectrum, n);  // checks the options
  core::validateTangentOptions(o.tangent);
  const std::size_t total = o.spectrum.intervals();
  const std::size_t transient_steps =
      o.spectrum.transient > 0 ? static_cast<std::size_t>(std::ceil(
                                     o.spectrum.transient / o.spectrum.renormalise - 1e-9))
                               : 0;
  const std::size_t all_steps = transient_steps + total;
  if (o.checkpoint_every < 0)
    throw laws::InputError("lyapunov.checkpoint_every",
                           fmt::format("{} must be >= 0 (0: automatic)", o.checkpoint_every));
  const int every = o.checkpoint_every > 0
                        ? o.checkpoint_every
                        : static_cast<int>(std::max<std::size_t>(1, all_steps / 50));
  std::optional<json> montecarlo;
  if (!o.montecarlo.empty()) {
    if (!o.observer)
      throw laws::InputError("lyapunov.montecarlo",
                             "a montecarlo study's rates go beside the observer's exponent: ask "
                             "for the observer too");
    montecarlo = readMonteCarloRates(o.montecarlo);
  }
  if (o.observer) {
    ObserverExponentOptions oo = o.observer_options;
    oo.t_end = o.spectrum.t_end;
    oo.transient = o.spectrum.transient;
    oo.windows = o.spectrum.windows;
    oo.check();
  }
  const ojson fp = fingerprint(system, master, o, every);
  const auto checkpoint_path = o.out / "checkpoint.json";
  const auto running_path = o.out / "running.csv";
  LyapunovStudyOutcome outcome;
  Eigen::VectorXd x(n);
  x << master.q0, master.u0;
  double t0 = 0.0;
  std::size_t running_lines = 0, steps = 0;
  std::string running_text;
  std::optional<ObserverExponentProgress> observer_progress;  // from a checkpoint
  if (o.resume) {
    std::ifstream in(checkpoint_path);
    if (!in) {
      throw laws::InputError(
          "lyapunov.resume",
          fmt::format("{} has no checkpoint.json to resume from", o.out.string()));
    }
    ojson c;
    try {
      c = ojson::parse(in);
    } catch (const ojson::exception&) {
      throw laws::InputError("lyapunov.resume",
                             fmt::format("{}: not a JSON checkpoint", checkpoint_path.string()));
    }
    if (!c.contains("fingerprint") || !c.contains("spectrum") || !c.contains("x"))
      throw laws::InputError("lyapunov.resume", fmt::format("{}: not a lyapunov checkpoint",
                                                            checkpoint_path.string()));
    checkFingerprint(fp, c["fingerprint"], checkpoint_path);
    spectrum.restore(json::parse(c["spectrum"].dump()));
    t0 = c["t"].get<double>();
    for (Eigen::Index i = 0; i < n; ++i) x(i) = c["x"][static_cast<std::size_t>(i)].get<double>();
    running_lines = c["running_lines"].get<std::size_t>();
    if (c.contains("observer")) observer_progress = progressFrom(c["observer"], checkpoint_path);
    steps = c["steps"].get<std::size_t>();
    running_text = runningPrefix(running_path, running_lines, spectrum.basis().cols());
    outcome.resumed = true;
    outcome.resumed_from = t0;
    prepareOutputDirectory(o.out, [] {
      auto f = figureFiles("figure");
      for (const char* name : {"summary.json", "histogram.csv", "windows.csv"}) f.push_back(name);
      return f;
    }());
  } else {
    auto files = figureFiles("figure");
    for (const char* name :
         {"summary.json", "running.csv", "checkpoint.json", "histogram.csv", "windows.csv"})
      files.push_back(name);
    prepareOutputDirectory(o.out, files);
    running_text = runningHeader(spectrum.basis().cols());
  }
  writeFileAtomically(running_path, running_text);
  std::ofstream running(running_path, std::ios::app);
  if (!running) throw core::IoError(fmt::format("cannot open {} to append", running_path.string()));
  auto flushRunning = [&] {
    running.flush();
    if (!running) throw core::IoError(fmt::format("cannot write {}", running_path.string()));
  };
  if (o.on_phase) o.on_phase("spectrum");
  PropagatorStepper stepper(system, o.tangent, x, t0);
  // checkpoint.json: the fingerprint, the propagator's state and time, the spectrum's state,
  // running.csv's line count and, in the observer's phase, the observer's progress.
  auto writeCheckpoint = [&](const Eigen::VectorXd& xs, double ts,
                             const ObserverExponentProgress* observer) {
    ojson c;
    c["fingerprint"] = fp;
    c["t"] = ts;
    c["x"] = std::vector<double>(xs.data(), xs.data() + xs.size());
    c["steps"] = steps;
    c["running_lines"] = running_lines;
    c["spectrum"] = ojson::parse(spectrum.state().dump());
    if (observer != nullptr) c["observer"] = progressJson(*observer);
    writeFileAtomically(checkpoint_path, c.dump() + "\n");
  };
  // Every checkpoint is written at a restart, where the count starts again: 0 on a resume too
  // (steps % every is not, after a checkpoint a persistent contact deferred).
  std::size_t since_checkpoint = 0;
  bool stopped = false;
  while (!spectrum.done()) {
    if (o.stop && o.stop->load()) {
      stopped = true;
      break;
    }
    const std::size_t summed_before = spectrum.running().interval;
    spectrum.step(stepper);
    ++steps;
    ++since_checkpoint;
    const LyapunovRunning now = spectrum.running();
    if (now.interval > summed_before) {  // a summed interval (not the transient's)
      running << runningLine(now);
      ++running_lines;
    }
    if (o.on_progress) o.on_progress(steps, all_steps);
    if (since_checkpoint >= static_cast<std::size_t>(every) && !spectrum.done() &&
        !stepper.propagator().inPersistentContact()) {
      // Restart (part of the run, resumed or not) and checkpoint.
      const Eigen::VectorXd xs = stepper.propagator().state();
      const double ts = stepper.propagator().time();
      stepper.restart(xs, ts);
      flushRunning();
      writeCheckpoint(xs, ts, nullptr);
      since_checkpoint = 0;
    }
  }
  flushRunning();
  running.close();
  if (stopped) {
    outcome.complete = false;
    outcome.spectrum = spectrum.result();
    return outcome;
  }
  outcome.spectrum = spectrum.result();
  if (o.observer) {
    if (o.on_phase) o.on_phase("observer");
    ObserverExponentOptions oo = o.observer_options;
    oo.t_end = o.spectrum.t_end;
    oo.transient = o.spectrum.transient;
    oo.windows = o.spectrum.windows;
    oo.stop = o.stop;
    oo.on_progress = o.on_progress;
    // Checkpoints of the observer's phase: at its start (the finished spectrum), about 50 over
    // its segments, and at an interrupt; the spectrum's state in them is the final one.
    const Eigen::VectorXd xs = stepper.propagator().state();
    const double ts = stepper.propagator().time();
    oo.checkpoint_every =
        std::max<std::size_t>(1, static_cast<std::size_t>(o.spectrum.t_end / oo.interval) / 50);
    oo.on_checkpoint = [&](const ObserverExponentProgress& p) { writeCheckpoint(xs, ts, &p); };
    if (observer_progress) oo.resume = &*observer_progress;
    outcome.observer = observerExponent(system, master, oo);
    if (!outcome.observer->complete) {
      outcome.complete = false;
      return outcome;
    }
  }
  // Data for the figure, then the summary, the picture last.
  const LyapunovResult& r = outcome.spectrum;
  {
    std::string h = "lo,hi,count\n";
    for (std::size_t b = 0; b < r.histogram_counts.size() && b + 1 < r.histogram_edges.size(); ++b)
      h += fmt::format("{:.17g},{:.17g},{}\n", r.histogram_edges[b], r.histogram_edges[b + 1],
                       r.histogram_counts[b]);
    writeFileAtomically(o.out / "histogram.csv", h);
    std::string w = "window,start,end";
    for (Eigen::Index i = 0; i < r.windows.rows(); ++i) w += fmt::format(",lambda_{}", i + 1);
    w += "\n";
    for (Eigen::Index j = 0; j < r.windows.cols(); ++j) {
      w += fmt::format("{},{},{}", j, csvNumber(r.window_start[static_cast<std::size_t>(j)]),
                       csvNumber(r.window_end[static_cast<std::size_t>(j)]));
      for (Eigen::Index i = 0; i < r.windows.rows(); ++i) {
        w += ',';
        w += csvNumber(r.windows(i, j));
      }
      w += "\n";
    }
    writeFileAtomically(o.out / "windows.csv", w);
  }
  json summary;
  json run;
  run["status"] = "complete";
  run["system"] = o.system_label.empty() ? system.name() : o.system_label;
  addProvenance(run, o.command_line);
  if (outcome.resumed) run["resumed_from_t"] = outcome.resumed_from;
  summary["run"] = run;
  json opts;
  opts["t_end"] = o.spectrum.t_end;
  opts["transient"] = o.spectrum.transient;
  opts["renormalise"] = o.spectrum.renormalise;
  opts["exponents"] = spectrum.basis().cols();
  opts["windows"] = o.spectrum.windows;
  opts["finite_time_intervals"] = o.spectrum.finite_time_intervals;
  opts["histogram_bins"] = o.spectrum.histogram_bins;
  opts["capture_rank_tolerance"] = o.spectrum.capture_rank_tolerance;
  opts["checkpoint_every"] = every;
  opts["integrator"] = core::toString(o.tangent.simulation.integrator.kind);
  summary["options"] = opts;
  summary["spectrum"] = spectrumJson(r);
  summary["spectrum"]["note"] =
      "exponents in 1/s, in QR order; \"-inf\": a capture into persistent contact removed the "
      "direction (minus_infinity_since: when); uncertainty: standard error over the windows";
  if (outcome.observer) {
    const auto& ob = *outcome.observer;
    json j;
    j["error_exponent"] = number(ob.exponent);
    j["uncertainty"] = number(ob.uncertainty);
    j["V_decay_rate"] = number(ob.V_decay_rate);
    j["windows"] = numbers(ob.windows);
    j["window_start"] = numbers(ob.window_start);
    j["window_end"] = numbers(ob.window_end);
    j["interval"] = o.observer_options.interval;
    j["size"] = o.observer_options.size;
    j["state_scale"] = ob.state_scale;
    j["error_size"] = ob.error_size;
    j["segments"] = ob.segments;
    j["longest_segment"] = ob.longest_segment;
    j["smallest_growth"] = ob.smallest_growth;
    j["note"] =
        "error_exponent: the rate of |e|_E = sqrt(2 V) (1/s, negative: contracting); "
        "V_decay_rate = -2 error_exponent, the quantity montecarlo's rate quantiles estimate";
    if (montecarlo) j["montecarlo"] = *montecarlo;
    summary["observer"] = j;
  }
  writeFileAtomically(o.out / "summary.json", summary.dump(2) + "\n");
  if (o.figure) {
    const std::string title = fmt::format("impactkit lyapunov: {}",
                                          o.system_label.empty() ? system.name() : o.system_label);
    runGnuplot(o.out, "figure",
               figureScript(r, title, outcome.observer.has_value(),
                            outcome.observer ? outcome.observer->exponent : 0.0));
  }
  return outcome;
}

}  // namespace impactkit::analysis
