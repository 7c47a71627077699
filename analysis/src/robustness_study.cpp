#include "impactkit/analysis/robustness_study.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <boost/math/distributions/students_t.hpp>
#include <cmath>
#include <map>
#include <nlohmann/json.hpp>
#include <random>
#include <set>

#include "impactkit/analysis/atomic_file.hpp"
#include "impactkit/analysis/gnuplot.hpp"
#include "impactkit/analysis/monte_carlo.hpp"
#include "impactkit/analysis/study_runner.hpp"
#include "impactkit/core/engine/master_simulation.hpp"
#include "impactkit/core/io/io_error.hpp"
#include "impactkit/core/io/system_file.hpp"
#include "impactkit/core/model/linear_lagrangian_system.hpp"
#include "impactkit/laws/errors.hpp"
#include "trial_store.hpp"

namespace impactkit::analysis {

namespace fs = std::filesystem;
using json = nlohmann::ordered_json;

namespace {

// The streams of streamSeed: 2 is montecarlo's trial stream (the same slave initial states),
// 4 the noise seed of trial i (the same noise draws at every level of a kind: common random
// numbers, so the level's effect is not mixed with the draw's).
constexpr std::uint64_t kTrialStream = 2, kNoiseStream = 4;

struct SubStudy {
  std::string kind;
  double level = 0.0;
  core::GatingKind gating = core::GatingKind::None;
};

std::string gatingName(core::GatingKind g) {
  return core::toString(g);
}

/// Linear-interpolation quantile (type 7) of sorted values.
double quantile(const std::vector<double>& sorted, double p) {
  if (sorted.empty()) return NAN;
  const double h = p * static_cast<double>(sorted.size() - 1);
  const auto lo = static_cast<std::size_t>(std::floor(h));
  const std::size_t hi = std::min(lo + 1, sorted.size() - 1);
  return sorted[lo] + (h - static_cast<double>(lo)) * (sorted[hi] - sorted[lo]);
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return quantile(v, 0.5);
}

json number(double x) {
  return std::isfinite(x) ? json(x) : json(nullptr);
}

double fromJson(const json& j) {
  return j.is_number() ? j.get<double>() : NAN;
}

struct Master {
  std::vector<double> t;
  std::vector<Eigen::VectorXd> q, u;
  core::EventLog log;
};

struct TrialResult {
  bool ok = false;
  std::string message;
  double floor = NAN, t_reach = NAN, worst_increase = 0.0, V0 = NAN, V_end = NAN;
  long rejected = 0, missed = 0, spurious = 0, swapped = 0;
  std::vector<double> envelope;
};

class Study final : public StudyUnits {
 public:
  Study(const core::SystemDescription& d, const RobustnessOptions& o) : desc_(d), o_(o), sys_(d) {}

  RobustnessOutcome run() {
    validate();
    for (const auto& n : o_.noise)
      for (double level : n.levels)
        for (auto g : o_.gating) subs_.push_back({n.kind, level, g});
    StudyRunnerOptions r = studyRunnerOptions(o_);
    r.results = "trials.jsonl";
    r.fingerprint = fingerprintJson();
    r.files = robustnessFiles();
    r.out_field = "robustness.out";
    StudyRunner runner(std::move(r));
    (void)runner.run(*this);
    const nlohmann::json end = runner.finish([&] {
      const RobustnessOutcome outcome = writeResults();
      return nlohmann::json{{"trials_done", outcome.trials_done},
                            {"trials_failed", outcome.trials_failed},
                            {"complete", outcome.complete}};
    });
    RobustnessOutcome outcome;
    outcome.trials_done = end["trials_done"];
    outcome.trials_failed = end["trials_failed"];
    outcome.complete = end["complete"];
    return outcome;
  }

  // StudyUnits: a unit is one (sub-study, trial) still to do; its record one line of
  // trials.jsonl.
  bool resumeLine(const std::string& text, const std::string& where) override {
    try {
      json j = json::parse(text);
      const int s = j.at("study").get<int>(), i = j.at("trial").get<int>();
      if (s < 0 || s >= static_cast<int>(subs_.size()) || i < 0 || i >= o_.trials)
        throw std::invalid_argument("out of range");
      finished_.insert({s, i});
      done_[{s, i}] = std::move(j);
      return true;
    } catch (const std::exception&) {
      throw laws::InputError("monte_carlo.resume", where + ": not a trial line of this study");
    }
  }
  [[nodiscard]] std::string resumeState() const override {
    nlohmann::json keys = nlohmann::json::array();
    for (const auto& [s, i] : finished_) keys.push_back({s, i});
    return keys.dump();
  }
  void adoptResumeState(const std::string& state) override {
    for (const auto& k : nlohmann::json::parse(state))
      finished_.emplace(k[0].get<int>(), k[1].get<int>());
  }
  std::size_t plan(int /*workers*/) override {
    for (int s = 0; s < static_cast<int>(subs_.size()); ++s)
      for (int i = 0; i < o_.trials; ++i)
        if (!finished_.contains({s, i})) todo_.emplace_back(s, i);
    return todo_.size();
  }
  [[nodiscard]] std::size_t pendingRecords() const override { return todo_.size(); }
  void assign(const std::vector<std::size_t>& mine) override {
    if (!mine.empty()) runMaster();
  }
  bool run(std::size_t unit, const std::function<bool(StudyRecord)>& emit) override {
    const auto [s, i] = todo_[unit];
    const TrialResult r = runTrial(subs_[static_cast<std::size_t>(s)], i);
    json line = lineOf(s, i, r);
    std::string text = line.dump();
    (void)emit({std::move(text), "", std::move(line)});
    return true;
  }
  bool accept(StudyRecord& record) override {
    auto* p = std::any_cast<json>(&record.payload);
    json j = p ? std::move(*p) : json::parse(record.line);
    const std::pair<int, int> key{j.at("study").get<int>(), j.at("trial").get<int>()};
    if (done_.contains(key)) return false;
    done_[key] = std::move(j);
    return true;
  }

 private:
  void validate() const {
    auto bad = [](const std::string& member, const std::string& message) {
      return laws::InputError("robustness." + member, message);
    };
    if (o_.noise.empty()) throw bad("noise", "no noise kind given (e.g. --jitter 0,1e-5,1e-4)");
    std::set<std::string> seen;
    for (const auto& n : o_.noise) {
      (void)noiseModel(n.kind, 0.0);  // the kind exists
      if (!seen.insert(n.kind).second) throw bad(n.kind, "given twice");
      if (n.levels.empty()) throw bad(n.kind, "no levels");
      for (double level : n.levels) {
        try {
          validateMeasurementModel(noiseModel(n.kind, level), desc_.contacts());
        } catch (const laws::InputError& e) {
          throw bad(n.kind, fmt::format("level {}: {}", level, e.message()));
        } catch (const std::invalid_argument& e) {
          throw bad(n.kind, fmt::format("level {}: {}", level, e.what()));
        }
      }
    }
    if (o_.gating.empty()) throw bad("gating", "no gate given (none, window or none,window)");
    for (std::size_t a = 0; a < o_.gating.size(); ++a)
      for (std::size_t b = 0; b < a; ++b)
        if (o_.gating[a] == o_.gating[b]) throw bad("gating", "a gate given twice");
    core::GatingOptions g = o_.gate;
    g.kind = core::GatingKind::Window;
    core::validateGating(g, sys_);
    if (o_.trials < 1) throw bad("trials", "must be >= 1");
    if (!(std::isfinite(o_.t_end) && o_.t_end > 0)) throw bad("t_end", "must be finite and > 0");
    if (o_.threads < 0 || o_.threads > maxMonteCarloThreads())
      throw bad("threads", fmt::format("must be 0 or 1..{}", maxMonteCarloThreads()));
    if (!o_.box.empty() && o_.box.size() != 2 * static_cast<std::size_t>(desc_.dofs()))
      throw bad("box", fmt::format("{} intervals for {} state components (q then u)", o_.box.size(),
                                   2 * desc_.dofs()));
    for (const auto& [lo, hi] : o_.box)
      if (!(lo <= hi) || !std::isfinite(lo) || !std::isfinite(hi))
        throw bad("box", "an interval is not finite lo <= hi");
    if (!(o_.tail_fraction > 0 && o_.tail_fraction <= 1))
      throw bad("tail_fraction", "must be in (0, 1]");
    if (!(o_.v_sync > 0 && std::isfinite(o_.v_sync))) throw bad("v_sync", "must be finite and > 0");
    if (o_.envelope_points < 2 || o_.envelope_points > 10000)
      throw bad("envelope_points", "must be in 2..10000");
    if (!desc_.master || !desc_.slave) throw bad("system", "the system needs a master and a slave");
    if (o_.out.empty()) throw bad("out", "no output directory");
  }

  json fingerprintJson() const {
    json f;
    f["system"] = desc_.name;
    f["system-content-hash"] = systemContentHash(desc_);
    json noise = json::object();
    for (const auto& n : o_.noise) noise[n.kind] = n.levels;
    f["noise"] = noise;
    json gates = json::array();
    for (auto g : o_.gating) gates.push_back(gatingName(g));
    f["gating"] = gates;
    f["gating-window"] = o_.gate.ratio;
    f["gating-floor"] = o_.gate.floor;
    f["gating-memory"] = o_.gate.memory;
    f["gating-reopen"] = o_.gate.reopen_after;
    if (o_.gate.move || o_.gate.fill) {  // absent when off: older studies resume unchanged
      f["gating-move"] = o_.gate.move;
      f["gating-fill"] = o_.gate.fill;
      f["gating-sync-v"] = o_.gate.sync_v;
    }
    f["trials"] = o_.trials;
    f["t-end"] = o_.t_end;
    f["seed"] = o_.seed;
    json box = json::array();
    for (const auto& [lo, hi] : o_.box) box.push_back({lo, hi});
    f["slave-box"] = box;
    f["tail"] = o_.tail_fraction;
    f["v-sync"] = o_.v_sync;
    f["envelope-points"] = o_.envelope_points;
    const auto& s = o_.simulation;
    f["integrator"] = core::toString(s.integrator.kind);
    f["rtol"] = s.integrator.rtol;
    f["atol"] = s.integrator.atol;
    f["dt-output"] = s.dt_output;
    return f;
  }

  void runMaster() {
    core::RunHooks hooks;
    hooks.on_sample = [&](const core::Sample& s) {
      if (s.kind != core::SampleKind::Grid) return;
      master_.t.push_back(s.t);
      master_.q.push_back(s.q_m);
      master_.u.push_back(s.u_m);
    };
    auto r = core::simulateMaster(sys_, *desc_.master, o_.t_end, o_.simulation, hooks);
    master_.log = std::move(r.log);
  }

  Eigen::VectorXd slaveState(int trial) const {
    const int f = desc_.dofs();
    Eigen::VectorXd x(2 * f);
    x << desc_.slave->q0, desc_.slave->u0;
    std::mt19937_64 rng(streamSeed(o_.seed, kTrialStream, static_cast<std::uint64_t>(trial)));
    for (Eigen::Index k = 0; k < x.size() && !o_.box.empty(); ++k) {
      const auto [lo, hi] = o_.box[static_cast<std::size_t>(k)];
      x(k) += std::uniform_real_distribution<double>(lo, hi)(rng);
    }
    return x;
  }

  TrialResult runTrial(const SubStudy& sub, int trial) const {
    TrialResult r;
    try {
      const auto c = corruptEventLog(
          master_.log, noiseModel(sub.kind, sub.level),
          streamSeed(o_.seed, kNoiseStream, static_cast<std::uint64_t>(trial)), o_.t_end);
      r.missed = c.missed + c.dead_time;
      r.spurious = c.spurious;
      r.swapped = c.swapped;
      const int f = desc_.dofs();
      const Eigen::VectorXd x0 = slaveState(trial);
      core::SlaveOptions so;
      so.gating = o_.gate;
      so.gating.kind = sub.gating;
      if (sub.gating == core::GatingKind::None) so.gating.move = so.gating.fill = false;
      std::vector<double> V(master_.t.size(), NAN);
      std::size_t j = 0;
      core::RunHooks hooks;
      Eigen::VectorXd dq(f), du(f);
      hooks.on_sample = [&](const core::Sample& s) {
        if (s.kind != core::SampleKind::Grid) return;
        while (j < master_.t.size() && master_.t[j] < s.t) ++j;
        if (j == master_.t.size() || master_.t[j] != s.t) return;
        dq = master_.q[j] - s.q_s;
        du = master_.u[j] - s.u_s;
        V[j] = sys_.incrementalEnergy(dq, du);
      };
      // latency-known: a sensor whose latency d is known, compensated as observe
      // --latency-compensation d does (compensateLatency).
      const core::EventLog measured =
          sub.kind == "latency-known" ? compensateLatency(c.measured, sub.level) : c.measured;
      const auto res =
          core::simulateSlave(sys_, measured, core::InitialState{x0.head(f), x0.tail(f)}, o_.t_end,
                              o_.simulation, so, hooks);
      r.rejected = res.slave.gate_rejected;
      metrics(V, r);
      r.ok = true;
    } catch (const std::exception& e) {
      r.ok = false;
      r.message = e.what();
    }
    return r;
  }

  void metrics(const std::vector<double>& V, TrialResult& r) const {
    const auto& t = master_.t;
    for (double v : V)
      if (!std::isfinite(v)) throw laws::NumericalError("V is not finite on the grid");
    if (V.empty()) throw laws::NumericalError("no grid samples");
    r.V0 = V.front();
    r.V_end = V.back();
    const double t_tail = (1.0 - o_.tail_fraction) * o_.t_end;
    std::vector<double> tail;
    for (std::size_t k = 0; k < V.size(); ++k)
      if (t[k] >= t_tail) tail.push_back(V[k]);
    r.floor = median(tail);
    // Reached: the first grid time from which V <= v_sync holds to the end.
    std::size_t first = V.size();
    for (std::size_t k = V.size(); k-- > 0;) {
      if (!(V[k] <= o_.v_sync)) break;
      first = k;
    }
    r.t_reach = first < V.size() ? t[first] : NAN;
    r.worst_increase = 0.0;
    for (std::size_t k = 1; k < V.size(); ++k)
      r.worst_increase = std::max(r.worst_increase, V[k] - V[k - 1]);
    const auto E = static_cast<std::size_t>(o_.envelope_points);
    for (std::size_t e = 0; e < E; ++e)
      r.envelope.push_back(V[(e * (V.size() - 1) + (E - 1) / 2) / (E - 1)]);
  }

  json lineOf(int s, int i, const TrialResult& r) const {
    const auto& sub = subs_[static_cast<std::size_t>(s)];
    json j;
    j["study"] = s;
    j["trial"] = i;
    j["kind"] = sub.kind;
    j["level"] = sub.level;
    j["gating"] = gatingName(sub.gating);
    j["status"] = r.ok ? "ok" : "error";
    if (!r.ok) {
      j["message"] = r.message;
      return j;
    }
    j["V0"] = number(r.V0);
    j["V_floor"] = number(r.floor);
    j["V_end"] = number(r.V_end);
    j["reached"] = std::isfinite(r.t_reach);
    j["t_reach"] = number(r.t_reach);
    j["worst_V_increase"] = number(r.worst_increase);
    j["rejected"] = r.rejected;
    j["missed"] = r.missed;
    j["spurious"] = r.spurious;
    j["swapped"] = r.swapped;
    json env = json::array();
    for (double v : r.envelope) env.push_back(number(v));
    j["V_envelope"] = env;
    return j;
  }

  struct Level {
    SubStudy sub;
    int ok = 0, failed = 0, reached = 0;
    std::vector<double> floors, t_reach, worst;
    std::vector<std::vector<double>> envelopes;
    double q05 = NAN, q50 = NAN, q95 = NAN;
  };

  RobustnessOutcome writeResults() const;

  const core::SystemDescription& desc_;
  const RobustnessOptions& o_;
  core::LinearLagrangianSystem sys_;
  std::vector<SubStudy> subs_;
  std::map<std::pair<int, int>, json> done_;  // the root's finished trials
  std::set<std::pair<int, int>> finished_;    // the trials done before this run (every rank)
  std::vector<std::pair<int, int>> todo_;     // the trials still to do
  Master master_;
};

json fitJson(const SlopeFit& f) {
  json j;
  j["slope"] = number(f.slope);
  j["ci95_half_width"] = number(f.half_width);
  j["ci95"] = {number(f.slope - f.half_width), number(f.slope + f.half_width)};
  j["intercept"] = number(f.intercept);
  j["points"] = f.points;
  return j;
}

RobustnessOutcome Study::writeResults() const {
  RobustnessOutcome outcome;
  std::vector<Level> levels(subs_.size());
  for (std::size_t s = 0; s < subs_.size(); ++s) levels[s].sub = subs_[s];
  for (const auto& [key, j] : done_) {
    Level& L = levels[static_cast<std::size_t>(key.first)];
    ++outcome.trials_done;
    if (j.value("status", "") != "ok") {
      ++L.failed;
      ++outcome.trials_failed;
      continue;
    }
    ++L.ok;
    L.floors.push_back(fromJson(j["V_floor"]));
    L.worst.push_back(fromJson(j["worst_V_increase"]));
    if (j["reached"].get<bool>()) {
      ++L.reached;
      L.t_reach.push_back(fromJson(j["t_reach"]));
    }
    std::vector<double> env;
    for (const auto& v : j["V_envelope"]) env.push_back(fromJson(v));
    L.envelopes.push_back(std::move(env));
  }
  outcome.complete = outcome.trials_done == static_cast<int>(subs_.size()) * o_.trials;
  json out_levels = json::array();
  for (auto& L : levels) {
    std::vector<double> f = L.floors;
    std::sort(f.begin(), f.end());
    L.q05 = quantile(f, 0.05);
    L.q50 = quantile(f, 0.5);
    L.q95 = quantile(f, 0.95);
    json j;
    j["kind"] = L.sub.kind;
    j["level"] = L.sub.level;
    j["gating"] = gatingName(L.sub.gating);
    j["trials"] = L.ok;
    j["failed"] = L.failed;
    j["V_floor"] = {{"q05", number(L.q05)}, {"q50", number(L.q50)}, {"q95", number(L.q95)}};
    j["fraction_reached"] = L.ok ? number(static_cast<double>(L.reached) / L.ok) : json(nullptr);
    if (L.ok) {
      const auto [lo, hi] = wilsonInterval(L.reached, L.ok);
      j["fraction_reached_ci95"] = {lo, hi};
    }
    j["median_t_reach"] = number(L.t_reach.empty() ? NAN : median(L.t_reach));
    j["worst_V_increase"] = {
        {"max", number(L.worst.empty() ? NAN : *std::max_element(L.worst.begin(), L.worst.end()))},
        {"median", number(L.worst.empty() ? NAN : median(L.worst))}};
    out_levels.push_back(j);
  }
  // Fits per kind and gate over the nonzero levels with a positive floor.
  json fits = json::array();
  struct Curve {
    std::string kind;
    core::GatingKind gating;
    SlopeFit medians, trials;
    std::vector<const Level*> levels;
  };
  std::vector<Curve> curves;
  for (const auto& n : o_.noise) {
    for (auto g : o_.gating) {
      Curve c{n.kind, g, {}, {}, {}};
      std::vector<double> xm, ym, xt, yt;
      for (const auto& L : levels) {
        if (L.sub.kind != n.kind || L.sub.gating != g) continue;
        c.levels.push_back(&L);
        if (!(L.sub.level > 0)) continue;
        if (L.q50 > 0) {
          xm.push_back(std::log10(L.sub.level));
          ym.push_back(std::log10(L.q50));
        }
        for (double v : L.floors) {
          if (!(v > 0)) continue;
          xt.push_back(std::log10(L.sub.level));
          yt.push_back(std::log10(v));
        }
      }
      c.medians = fitLine(xm, ym);
      c.trials = fitLine(xt, yt);
      json j;
      j["kind"] = n.kind;
      j["gating"] = gatingName(g);
      j["median_floor_fit"] = fitJson(c.medians);
      j["trial_floor_fit"] = fitJson(c.trials);
      fits.push_back(j);
      curves.push_back(std::move(c));
    }
  }
  json summary;
  summary["command"] = o_.command_line;
  summary["study"] = fingerprintJson();
  summary["run"] = {{"trials_done", outcome.trials_done},
                    {"trials_failed", outcome.trials_failed},
                    {"complete", outcome.complete}};
  summary["results"] = {{"levels", out_levels}, {"fits", fits}};
  writeFileAtomically(o_.out / "summary.json", summary.dump(2) + "\n");

  // report.md
  std::string md = fmt::format("# Robustness study: {}\n\n", desc_.name);
  md += fmt::format("`{}`\n\n", o_.command_line);
  md += fmt::format(
      "{} trials per level over {} s; V floor = median of V (eq. 47) over the last {:.3g} of "
      "the run; reached: V <= {:g} from some grid time to the end; worst increase: the largest "
      "V(t_k) - V(t_k-1) between grid samples.{}\n\n",
      o_.trials, o_.t_end, o_.tail_fraction, o_.v_sync,
      outcome.complete ? "" : " **Incomplete** (`--resume` continues).");
  md +=
      "| kind | level | gate | trials | V floor q05 | q50 | q95 | reached | median t | worst "
      "increase (max) |\n|---|---|---|---|---|---|---|---|---|---|\n";
  for (const auto& L : levels) {
    md += fmt::format(
        "| {} | {:g} | {} | {} | {:.3g} | {:.3g} | {:.3g} | {} / {} | {} | {} |\n", L.sub.kind,
        L.sub.level, gatingName(L.sub.gating), L.ok, L.q05, L.q50, L.q95, L.reached, L.ok,
        L.t_reach.empty() ? std::string("-") : fmt::format("{:.4g}", median(L.t_reach)),
        L.worst.empty() ? std::string("-")
                        : fmt::format("{:.3g}", *std::max_element(L.worst.begin(), L.worst.end())));
  }
  md +=
      "\nLog-log slopes of the V floor against the level (nonzero levels; 95 % CI):\n\n"
      "| kind | gate | slope of the medians | slope over every trial |\n|---|---|---|---|\n";
  auto fitText = [](const SlopeFit& f) {
    if (f.points < 2 || !std::isfinite(f.slope)) return std::string("-");
    return std::isfinite(f.half_width)
               ? fmt::format("{:.3f} +- {:.3f} ({} points)", f.slope, f.half_width, f.points)
               : fmt::format("{:.3f} ({} points, no CI)", f.slope, f.points);
  };
  for (const auto& c : curves)
    md += fmt::format("| {} | {} | {} | {} |\n", c.kind, gatingName(c.gating), fitText(c.medians),
                      fitText(c.trials));
  md += "\n![V floor](floor.svg)\n\n![V(t)](vt.svg)\n";
  writeFileAtomically(o_.out / "report.md", md);

  if (!o_.figure) return outcome;
  // floor.dat: one block per curve (level, q05, q50, q95).
  std::string dat;
  int blocks = 0;
  std::string plot;
  std::map<std::string, int> colour;
  for (const auto& c : curves) {
    std::string block;
    for (const Level* L : c.levels)
      if (L->sub.level > 0 && L->q50 > 0)
        block +=
            fmt::format("{:.17g} {:.17g} {:.17g} {:.17g}\n", L->sub.level, L->q05, L->q50, L->q95);
    if (block.empty()) continue;
    dat += fmt::format("# {} {}\n{}\n\n", c.kind, gatingName(c.gating), block);
    if (!colour.contains(c.kind)) colour[c.kind] = static_cast<int>(colour.size()) + 1;
    const bool gated = c.gating == core::GatingKind::Window;
    const std::string title = fmt::format(
        "{} {}: slope {}", c.kind, gated ? "gated" : "plain",
        c.medians.points >= 2
            ? (std::isfinite(c.medians.half_width)
                   ? fmt::format("{:.2f} +- {:.2f}", c.medians.slope, c.medians.half_width)
                   : fmt::format("{:.2f}", c.medians.slope))
            : std::string("-"));
    plot += fmt::format(
        "{}'floor.dat' index {} using 1:3:2:4 with yerrorlines lc {} dt {} lw 2 pt {} title {}",
        plot.empty() ? "plot " : ", \\\n     ", blocks, colour[c.kind], gated ? 2 : 1,
        gated ? 6 : 7, gnuplotString(title));
    ++blocks;
  }
  // vt.dat: per curve and shown level, the median over trials of V at the envelope instants.
  std::string vt_dat, vt_plot;
  int vt_blocks = 0;
  for (const auto& c : curves) {
    // A few levels: the first, the middle and the last of the kind.
    std::vector<const Level*> shown;
    const auto& ls = c.levels;
    for (std::size_t k : {std::size_t{0}, ls.size() / 2, ls.size() - 1})
      if (k < ls.size() && std::find(shown.begin(), shown.end(), ls[k]) == shown.end())
        shown.push_back(ls[k]);
    int style = 0;
    for (const Level* L : shown) {
      ++style;
      if (L->envelopes.empty()) continue;
      std::string block;
      const std::size_t E = L->envelopes.front().size();
      for (std::size_t e = 0; e < E; ++e) {
        std::vector<double> v;
        for (const auto& env : L->envelopes) v.push_back(env[e]);
        const double t = o_.t_end * static_cast<double>(e) / static_cast<double>(E - 1);
        const double m = median(v);
        if (m > 0) block += fmt::format("{:.17g} {:.17g}\n", t, m);
      }
      if (block.empty()) continue;
      vt_dat +=
          fmt::format("# {} {} {}\n{}\n\n", c.kind, L->sub.level, gatingName(c.gating), block);
      const bool gated = c.gating == core::GatingKind::Window;
      vt_plot += fmt::format("{}'vt.dat' index {} using 1:2 with lines lc {} dt {} lw 2 title {}",
                             vt_plot.empty() ? "plot " : ", \\\n     ", vt_blocks,
                             (colour.contains(c.kind) ? colour[c.kind] : 1) * 3 + style - 3 + 1,
                             gated ? 2 : 1,
                             gnuplotString(fmt::format("{} {:g} {}", c.kind, L->sub.level,
                                                       gated ? "gated" : "plain")));
      ++vt_blocks;
    }
  }
  writeFileAtomically(o_.out / "floor.dat", dat);
  writeFileAtomically(o_.out / "vt.dat", vt_dat);
  std::string script;
  for (const char* term : {"pngcairo size 1150,600", "svg size 1150,600"}) {
    const std::string ext = std::string(term).rfind("png", 0) == 0 ? "png" : "svg";
    script += fmt::format("set terminal {}\nset output 'floor.{}'\n", term, ext);
    script += fmt::format("set title {} noenhanced\n",
                          gnuplotString(fmt::format("{}: V floor (median, 5-95 %) vs noise level, "
                                                    "{} trials, {} s (solid plain, dashed gated)",
                                                    desc_.name, o_.trials, o_.t_end)));
    script +=
        "set logscale xy\nset format x '%.0e'\nset format y '%.0e'\nset grid\n"
        "set xlabel 'noise level (s, probability or 1/s)' noenhanced\n"
        "set ylabel 'V floor' noenhanced\nset key outside right top noenhanced\n"
        "set offsets graph 0.05, graph 0.05, graph 0.05, graph 0.05\n";
    if (!plot.empty()) {
      script += plot + "\n";
    } else {
      script +=
          "set label 1 'no nonzero level with a positive floor' at graph 0.3,0.5\n"
          "unset logscale\nplot [0:1][0:1] NaN notitle\n";
    }
    script += "unset label 1\nunset logscale\nset offsets 0, 0, 0, 0\n";
    script += fmt::format("set output 'vt.{}'\n", ext);
    script += fmt::format(
        "set title {} noenhanced\n",
        gnuplotString(fmt::format("{}: V(t), median over {} trials (solid plain, dashed gated)",
                                  desc_.name, o_.trials)));
    script +=
        "set logscale y\nset format x '%g'\nset format y '%.0e'\nset xlabel 't [s]'\n"
        "set ylabel 'V' noenhanced\nset key outside right noenhanced\n";
    script += (vt_plot.empty() ? std::string("plot [0:1][1:10] NaN notitle") : vt_plot) + "\n";
    script += "unset logscale\nunset key\n";
  }
  runGnuplot(o_.out, "figures", script);
  return outcome;
}

}  // namespace

const std::vector<std::string>& robustnessKinds() {
  static const std::vector<std::string> kinds{"jitter",    "miss", "false-rate", "latency",
                                              "dead-time", "swap", "clock",      "latency-known"};
  return kinds;
}

MeasurementModel noiseModel(const std::string& kind, double level) {
  MeasurementModel m;
  if (kind == "jitter") {
    m.jitter = level;
  } else if (kind == "miss") {
    m.p_miss = level;
  } else if (kind == "false-rate") {
    m.false_rate = level;
  } else if (kind == "latency" || kind == "latency-known") {
    m.latency = level;  // latency-known: the slave compensates it (runTrial)
  } else if (kind == "clock") {
    m.clock = level;
  } else if (kind == "dead-time") {
    m.dead_time = level;
  } else if (kind == "swap") {
    m.p_swap = level;
  } else {
    throw laws::InputError(
        "robustness.noise",
        "unknown noise kind '" + kind +
            "' (known: jitter, miss, false-rate, latency, dead-time, swap, clock, latency-known)");
  }
  return m;
}

SlopeFit fitLine(const std::vector<double>& x, const std::vector<double>& y) {
  SlopeFit fit;
  fit.points = static_cast<int>(x.size());
  fit.half_width = NAN;
  if (x.size() < 2) {
    fit.slope = fit.intercept = NAN;
    return fit;
  }
  const auto n = static_cast<double>(x.size());
  double mx = 0.0, my = 0.0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    mx += x[i] / n;
    my += y[i] / n;
  }
  double sxx = 0.0, sxy = 0.0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    sxx += (x[i] - mx) * (x[i] - mx);
    sxy += (x[i] - mx) * (y[i] - my);
  }
  if (!(sxx > 0)) {
    fit.slope = fit.intercept = NAN;
    return fit;
  }
  fit.slope = sxy / sxx;
  fit.intercept = my - fit.slope * mx;
  if (x.size() < 3) return fit;
  double ssr = 0.0;
  for (std::size_t i = 0; i < x.size(); ++i)
    ssr += std::pow(y[i] - fit.intercept - fit.slope * x[i], 2);
  const double se = std::sqrt(ssr / (n - 2.0) / sxx);
  const boost::math::students_t dist(n - 2.0);
  fit.half_width = boost::math::quantile(dist, 0.975) * se;
  return fit;
}

std::vector<std::string> robustnessFiles() {
  std::vector<std::string> files{"study.json", "trials.jsonl", "summary.json", "report.md",
                                 "floor.dat",  "vt.dat",       "floor.png",    "floor.svg",
                                 "vt.png",     "vt.svg"};
  for (auto& f : figureFiles("figures")) files.push_back(std::move(f));
  return files;
}

RobustnessOutcome runRobustnessStudy(const core::SystemDescription& system,
                                     const RobustnessOptions& options) {
  Study study(system, options);
  return study.run();
}

}  // namespace impactkit::analysis
