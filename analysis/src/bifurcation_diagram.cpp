#include "impactkit/analysis/bifurcation_diagram.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <numbers>
#include <sstream>

#include "impactkit/analysis/atomic_file.hpp"
#include "impactkit/analysis/gnuplot.hpp"
#include "impactkit/analysis/impact_map.hpp"
#include "impactkit/analysis/monte_carlo.hpp"
#include "impactkit/analysis/poincare_map.hpp"
#include "impactkit/analysis/study_runner.hpp"
#include "impactkit/core/engine/master_simulation.hpp"
#include "impactkit/core/io/io_error.hpp"
#include "impactkit/core/io/system_file.hpp"
#include "impactkit/laws/errors.hpp"
#include "provenance.hpp"
#include "trial_store.hpp"

namespace impactkit::analysis {

namespace fs = std::filesystem;
using json = nlohmann::ordered_json;

std::string SectionChoice::name() const {
  return kind == SectionKind::Stroboscopic ? "strobe" : fmt::format("impact[{}]", contact);
}

SectionChoice parseSection(const std::string& text, const std::string& field) {
  std::string t;
  for (char c : text)
    if (c != ' ') t += c;
  if (t == "strobe") return {};
  if (t == "impact") return {SectionKind::Impact, 0};
  if (t.size() > 8 && t.rfind("impact[", 0) == 0 && t.back() == ']') {
    const std::string digits = t.substr(7, t.size() - 8);
    if (!digits.empty() && digits.size() < 7 &&
        std::all_of(digits.begin(), digits.end(), [](char c) { return c >= '0' && c <= '9'; }))
      return {SectionKind::Impact, std::stoi(digits)};
  }
  throw laws::InputError(field, "'" + text + "' (expected strobe, impact or impact[i])");
}

std::string SectionCoordinate::name() const {
  switch (kind) {
    case Q:
      return fmt::format("q{}", index);
    case U:
      return fmt::format("u{}", index);
    case Phase:
      return "phase";
    case Gamma:
      return "gamma";
  }
  return "";
}

SectionCoordinate parseSectionCoordinate(const std::string& text, int dofs,
                                         const SectionChoice& section, const std::string& field) {
  if (text == "phase") return {SectionCoordinate::Phase, 0};
  if (text == "gamma") {
    if (section.kind != SectionKind::Impact)
      throw laws::InputError(field, "gamma (the impact velocity) exists on an impact section only");
    return {SectionCoordinate::Gamma, 0};
  }
  if (text.size() >= 2 && (text[0] == 'q' || text[0] == 'u')) {
    const std::string digits = text.substr(1);
    if (digits.size() < 7 &&
        std::all_of(digits.begin(), digits.end(), [](char c) { return c >= '0' && c <= '9'; })) {
      const int i = std::stoi(digits);
      if (i >= dofs)
        throw laws::InputError(field, fmt::format("'{}': the system has {} degrees of freedom "
                                                  "(q0..q{}, u0..u{})",
                                                  text, dofs, dofs - 1, dofs - 1));
      return {text[0] == 'q' ? SectionCoordinate::Q : SectionCoordinate::U, i};
    }
  }
  throw laws::InputError(field, "'" + text + "' (expected q<i>, u<i>, phase or gamma)");
}

double SectionSample::coordinate(const SectionCoordinate& c, int dofs) const {
  switch (c.kind) {
    case SectionCoordinate::Q:
      return x(c.index);
    case SectionCoordinate::U:
      return x(dofs + c.index);
    case SectionCoordinate::Phase:
      return phase;
    case SectionCoordinate::Gamma:
      return gamma_minus;
  }
  return NAN;
}

SectionRun runSection(const core::LinearLagrangianSystem& system, const Eigen::VectorXd& x0,
                      int skip_periods, int periods, const SectionChoice& section,
                      const core::SimulationOptions& simulation, double frequency_tolerance,
                      const std::atomic<bool>* stop) {
  const int f = system.dofs();
  if (x0.size() != 2 * f)
    throw laws::InputError("bifurcation.x0",
                           fmt::format("has {} entries, expected {} (q, u)", x0.size(), 2 * f));
  if (periods < 1 || skip_periods < 0 || skip_periods > periods)
    throw laws::InputError("bifurcation.periods", "must be >= 1, with 0 <= skip <= periods");
  const double T = 2.0 * std::numbers::pi / forcingFrequency(system, frequency_tolerance);
  const double t_end = periods * T, t_skip = skip_periods * T;
  SectionRun run;
  core::RunHooks hooks;
  core::SimulationOptions o = simulation;
  std::optional<ImpactRecorder> recorder;
  // A sample at k T on the grid: the engine's grid instants are k dt_output (exactly k T).
  const double eps = 1e-9 * T;
  hooks.on_sample = [&](const core::Sample& s) {
    if (stop != nullptr && stop->load()) throw SweepInterrupted("bifurcation: interrupted");
    if (section.kind == SectionKind::Stroboscopic && s.kind == core::SampleKind::Grid &&
        s.t > t_skip + eps) {
      SectionSample p;
      p.t = s.t;
      p.phase = 0.0;
      p.x.resize(2 * f);
      p.x << s.q_m, s.u_m;
      run.samples.push_back(std::move(p));
    }
  };
  hooks.on_event = [&](const core::Event&) { ++run.events; };
  if (section.kind == SectionKind::Stroboscopic) {
    o.dt_output = T;
  } else {
    o.dt_output = t_end;
    recorder.emplace(system, section.contact, T, [&](const ImpactPoint& p) {
      if (p.t <= t_skip) return;
      SectionSample s;
      s.t = p.t;
      s.phase = p.phase;
      s.x = p.x;
      s.gamma_minus = p.gamma_minus;
      run.samples.push_back(std::move(s));
    });
    recorder->attach(hooks);
  }
  const auto r =
      core::simulateMaster(system, core::InitialState{x0.head(f), x0.tail(f)}, t_end, o, hooks);
  run.x_end.resize(2 * f);
  run.x_end << r.final_state.q_m, r.final_state.u_m;
  return run;
}

namespace {

std::string directionName(int d) {
  return d == 0 ? "up" : "down";
}

/// A number as the shortest text that reads back to the same double (CSV columns).
std::string exact(double v) {
  if (!std::isfinite(v)) return std::isnan(v) ? "nan" : (v > 0 ? "inf" : "-inf");
  return fmt::format("{}", v);
}

struct Chain {
  int direction = 0;
  std::vector<int> order;  // value indices in sweep order
};

struct ValueRecord {
  bool ok = false;
  std::string message;
  int samples = 0, distinct = 0;
  long events = 0;
  Eigen::VectorXd x_end;
  json line;
};

int distinctPoints(const std::vector<SectionSample>& s, double tol, double T, bool impact) {
  std::vector<const SectionSample*> reps;
  for (const auto& p : s) {
    bool found = false;
    for (const auto* r : reps) {
      const double scale = std::max(1.0, r->x.lpNorm<Eigen::Infinity>());
      if ((p.x - r->x).lpNorm<Eigen::Infinity>() <= tol * scale &&
          (!impact || std::abs(p.phase - r->phase) <= tol * T ||
           std::abs(std::abs(p.phase - r->phase) - T) <= tol * T)) {
        found = true;
        break;
      }
    }
    if (!found) reps.push_back(&p);
  }
  return static_cast<int>(reps.size());
}

class Sweep final : public StudyUnits {
 public:
  Sweep(const core::SystemDescription& d, const BifurcationOptions& o) : desc_(d), o_(o) {}

  BifurcationOutcome run() {
    validate();
    StudyRunnerOptions r = studyRunnerOptions(o_);
    r.results = "values.jsonl";
    r.side = "samples.csv";
    r.side_header = header();
    r.fingerprint = fingerprintJson();
    r.files = bifurcationFiles();
    r.out_field = "bifurcation.out";
    r.exists_hint = " exists (use --resume to continue the sweep, or another directory)";
    StudyRunner runner(std::move(r));
    const StudyRunStats stats = runner.run(*this);
    const nlohmann::json end = runner.finish([&] {
      BifurcationOutcome out;
      out.values_total = static_cast<int>(total_);
      out.values_done = static_cast<int>(done_.size());
      for (const auto& [key, rec] : done_)
        if (!rec.ok) ++out.values_failed;
      out.complete = done_.size() == total_;
      out.interrupted = stats.interrupted;
      if (out.complete) canonicalRewrite(runner);
      writeSummary(out);
      if (o_.figure && out.complete) renderDiagram();
      return nlohmann::json{{"values_done", out.values_done},
                            {"values_failed", out.values_failed},
                            {"values_total", out.values_total},
                            {"complete", out.complete},
                            {"interrupted", out.interrupted}};
    });
    BifurcationOutcome out;
    out.values_done = end["values_done"];
    out.values_failed = end["values_failed"];
    out.values_total = end["values_total"];
    out.complete = end["complete"];
    out.interrupted = end["interrupted"];
    return out;
  }

  // StudyUnits: a unit is one chain (a block of values in one direction, each value started
  // from the state the previous one ended in); its records are the values, one line of
  // values.jsonl each with its rows of samples.csv.
  bool resumeLine(const std::string& line, const std::string& where) override {
    try {
      auto [key, rec] = parseValueLine(json::parse(line));
      resumed_[key] = rec;
      done_[key] = std::move(rec);
      return true;
    } catch (const std::exception&) {
      throw laws::InputError("monte_carlo.resume", where + ": not a value line of this sweep");
    }
  }
  // samples.csv: keep the rows of finished values only (a value's rows precede its line in
  // values.jsonl: a kill between the two leaves rows that its rerun writes again).
  bool keepSideRow(const std::string& row) override {
    const auto c1 = row.find(','), c2 = row.find(',', c1 + 1);
    if (c1 == std::string::npos || c2 == std::string::npos) return false;
    const std::string d = row.substr(0, c1);
    int index = -1;
    try {
      index = std::stoi(row.substr(c1 + 1, c2 - c1 - 1));
    } catch (const std::exception&) {
      return false;
    }
    const int dir = d == "up" ? 0 : d == "down" ? 1 : -1;
    const auto it = done_.find({dir, index});
    return it != done_.end() && it->second.ok;
  }
  [[nodiscard]] std::string resumeState() const override {
    std::string lines;
    for (const auto& [key, rec] : resumed_) lines += rec.line.dump() + "\n";
    return lines;
  }
  void adoptResumeState(const std::string& state) override {
    std::istringstream in(state);
    for (std::string line; std::getline(in, line);) {
      auto [key, rec] = parseValueLine(json::parse(line));
      resumed_[key] = std::move(rec);
    }
  }
  std::size_t plan(int /*workers*/) override {
    for (auto& c : makeChains()) {
      total_ += c.order.size();
      const auto left =
          static_cast<std::size_t>(std::count_if(c.order.begin(), c.order.end(), [&](int i) {
            return !resumed_.contains({c.direction, i});
          }));
      pending_ += left;
      if (left > 0) chains_.push_back(std::move(c));
    }
    return chains_.size();
  }
  [[nodiscard]] std::size_t pendingRecords() const override { return pending_; }
  bool run(std::size_t unit, const std::function<bool(StudyRecord)>& emit) override {
    const Chain& chain = chains_[unit];
    Eigen::VectorXd x = start_;
    for (int index : chain.order) {
      const auto it = resumed_.find({chain.direction, index});
      if (it != resumed_.end()) {
        x = it->second.x_end;
        continue;
      }
      if (o_.stop && o_.stop->load()) return false;
      ValueRecord rec;
      std::string rows;
      try {
        rec = runValue(chain.direction, index, x, rows);
      } catch (const SweepInterrupted&) {
        return false;
      }
      x = rec.x_end;
      std::string line = rec.line.dump();
      if (!emit({std::move(line), std::move(rows), std::move(rec)})) return true;  // a failure
    }
    return true;
  }
  bool accept(StudyRecord& record) override {
    std::pair<std::pair<int, int>, ValueRecord> value;
    if (auto* p = std::any_cast<ValueRecord>(&record.payload)) {
      const std::string d = p->line.at("direction");
      value.first = {d == "up" ? 0 : 1, p->line.at("index").get<int>()};
      value.second = std::move(*p);
    } else {
      value = parseValueLine(json::parse(record.line));
    }
    if (done_.contains(value.first)) return false;
    done_[value.first] = std::move(value.second);
    return true;
  }

 private:
  void validate() {
    auto bad = [](const std::string& m, const std::string& msg) {
      return laws::InputError("bifurcation." + m, msg);
    };
    parameter_ = parseSystemParameter(o_.parameter);
    checkSystemParameter(parameter_, desc_);
    if (!std::isfinite(o_.from) || !std::isfinite(o_.to))
      throw bad("from", "the range must be finite");
    if (o_.values < 1 || o_.values > 1000000) throw bad("values", "must be in 1..1000000");
    if (o_.values > 1 && o_.from == o_.to) throw bad("to", "the range is empty (from = to)");
    checkSystemParameterValue(parameter_, o_.from);
    checkSystemParameterValue(parameter_, o_.to);
    if (o_.transient_periods < 0 || o_.transient_periods > 100000000)
      throw bad("transient_periods", "must be in 0..1e8");
    if (o_.sample_periods < 1 || o_.sample_periods > 1000000)
      throw bad("sample_periods", "must be in 1..1000000");
    if (!o_.up && !o_.down) throw bad("direction", "no direction (up, down or both)");
    if (o_.blocks < 1 || o_.blocks > o_.values) throw bad("blocks", "must be in 1..values");
    if (o_.threads < 0 || o_.threads > maxMonteCarloThreads())
      throw bad("threads", fmt::format("must be 0 or 1..{}", maxMonteCarloThreads()));
    if (!(o_.distinct_tolerance > 0.0) || !(o_.distinct_tolerance < 1.0))
      throw bad("distinct_tolerance", "must be in (0, 1)");
    if (o_.section.kind == SectionKind::Impact &&
        (o_.section.contact < 0 || o_.section.contact >= desc_.contacts()))
      throw bad("section", fmt::format("impact[{}]: the system has {} contacts (0-based)",
                                       o_.section.contact, desc_.contacts()));
    core::validateSimulationOptions(o_.simulation);
    coordinate_ = parseSectionCoordinate(
        o_.coordinate.empty() ? (o_.section.kind == SectionKind::Impact ? "gamma" : "q0")
                              : o_.coordinate,
        desc_.dofs(), o_.section, "bifurcation.coordinate");
    if (!desc_.master)
      throw bad("system", "the system has no master initial state (master.q0, master.u0)");
    start_.resize(2 * desc_.dofs());
    start_ << desc_.master->q0, desc_.master->u0;
    if (o_.out.empty()) throw bad("out", "no output directory");
    // The system must be periodic at the range's ends (and usable there).
    for (double p : {o_.from, o_.to}) {
      const auto sys = systemAtParameter(parameter_, desc_, p, true);
      (void)forcingFrequency(sys, o_.frequency_tolerance);
    }
  }

  [[nodiscard]] double valueAt(int j) const {
    if (o_.values == 1) return o_.from;
    if (j == o_.values - 1) return o_.to;
    return o_.from + (o_.to - o_.from) * static_cast<double>(j) / (o_.values - 1);
  }

  [[nodiscard]] std::vector<Chain> makeChains() const {
    std::vector<Chain> chains;
    for (int d = 0; d < 2; ++d) {
      if ((d == 0 && !o_.up) || (d == 1 && !o_.down)) continue;
      for (int b = 0; b < o_.blocks; ++b) {
        const int lo = static_cast<int>(static_cast<long>(o_.values) * b / o_.blocks);
        const int hi = static_cast<int>(static_cast<long>(o_.values) * (b + 1) / o_.blocks);
        Chain c;
        c.direction = d;
        for (int j = lo; j < hi; ++j) c.order.push_back(j);
        if (d == 1) std::reverse(c.order.begin(), c.order.end());
        chains.push_back(std::move(c));
      }
    }
    return chains;
  }

  [[nodiscard]] std::string header() const {
    const int f = desc_.dofs();
    std::string h = "direction,index,parameter,sample,t,phase";
    for (int i = 0; i < f; ++i) h += fmt::format(",q{}", i);
    for (int i = 0; i < f; ++i) h += fmt::format(",u{}", i);
    if (o_.section.kind == SectionKind::Impact) h += ",gamma";
    return h + "\n";
  }

  ValueRecord runValue(int direction, int index, const Eigen::VectorXd& x,
                       std::string& rows) const {
    ValueRecord rec;
    const double p = valueAt(index);
    rec.x_end = x;
    json line;
    line["direction"] = directionName(direction);
    line["index"] = index;
    line["parameter"] = p;
    try {
      const auto sys = systemAtParameter(parameter_, desc_, p, true);
      const double T = 2.0 * std::numbers::pi / forcingFrequency(sys, o_.frequency_tolerance);
      const int periods = o_.transient_periods + o_.sample_periods;
      const SectionRun run = runSection(sys, x, o_.transient_periods, periods, o_.section,
                                        o_.simulation, o_.frequency_tolerance, o_.stop);
      if (!run.x_end.allFinite())
        throw laws::NumericalError("the state is not finite at the end of the run");
      rec.ok = true;
      rec.x_end = run.x_end;
      rec.samples = static_cast<int>(run.samples.size());
      rec.events = run.events;
      rec.distinct = distinctPoints(run.samples, o_.distinct_tolerance, T,
                                    o_.section.kind == SectionKind::Impact);
      const int f = desc_.dofs();
      const std::string head = fmt::format("{},{},{}", directionName(direction), index, exact(p));
      for (std::size_t k = 0; k < run.samples.size(); ++k) {
        const auto& s = run.samples[k];
        rows += fmt::format("{},{},{},{}", head, k, exact(s.t), exact(s.phase));
        for (int i = 0; i < 2 * f; ++i) rows += fmt::format(",{}", exact(s.x(i)));
        if (o_.section.kind == SectionKind::Impact)
          rows += fmt::format(",{}", exact(s.gamma_minus));
        rows += "\n";
      }
      line["status"] = "ok";
      line["samples"] = rec.samples;
      line["distinct"] = rec.distinct;
      line["events"] = rec.events;
    } catch (const SweepInterrupted&) {
      throw;
    } catch (const std::exception& e) {
      // A value that cannot be run (a numerical failure, a system the parameter value makes
      // invalid) is recorded; the chain goes on from the state this value started from.
      rec.ok = false;
      rec.message = e.what();
      line["status"] = "failed";
      line["message"] = rec.message;
    }
    std::vector<double> xe(rec.x_end.data(), rec.x_end.data() + rec.x_end.size());
    line["x_end"] = xe;
    rec.line = line;
    return rec;
  }

  /// A line of values.jsonl as ((direction, index), record); throws if it is not one.
  [[nodiscard]] std::pair<std::pair<int, int>, ValueRecord> parseValueLine(const json& j) const {
    const int f = desc_.dofs();
    const std::string d = j.at("direction");
    const int dir = d == "up" ? 0 : d == "down" ? 1 : -1;
    const int index = j.at("index");
    if (dir < 0 || index < 0 || index >= o_.values) throw std::invalid_argument("range");
    ValueRecord r;
    r.ok = j.at("status") == "ok";
    if (!r.ok) r.message = j.value("message", "");
    const std::vector<double> xe = j.at("x_end");
    if (static_cast<int>(xe.size()) != 2 * f) throw std::invalid_argument("x_end");
    r.x_end = Eigen::Map<const Eigen::VectorXd>(xe.data(), 2 * f);
    r.samples = j.value("samples", 0);
    r.distinct = j.value("distinct", 0);
    r.events = j.value("events", 0L);
    r.line = j;
    return {{dir, index}, std::move(r)};
  }

  /// The ordered rewrite of a complete sweep: samples.csv by (direction, index, sample),
  /// values.jsonl by (direction, index).
  void canonicalRewrite(const StudyRunner& runner) const {
    std::ifstream in(runner.sidePath());
    std::string row;
    std::getline(in, row);
    struct Row {
      int dir, index, sample;
      std::string text;
    };
    std::vector<Row> rows;
    while (std::getline(in, row)) {
      std::stringstream ss(row);
      std::string d, i, p, s;
      std::getline(ss, d, ',');
      std::getline(ss, i, ',');
      std::getline(ss, p, ',');
      std::getline(ss, s, ',');
      rows.push_back({d == "up" ? 0 : 1, std::stoi(i), std::stoi(s), row});
    }
    in.close();
    std::stable_sort(rows.begin(), rows.end(), [](const Row& a, const Row& b) {
      return std::tie(a.dir, a.index, a.sample) < std::tie(b.dir, b.index, b.sample);
    });
    std::string text;
    for (const auto& r : rows) text += r.text + "\n";
    runner.rewriteSide(text);
    std::vector<std::string> values;
    for (const auto& [key, r] : done_) values.push_back(r.line.dump());
    runner.rewriteResults(values);
  }

  json fingerprintJson() const {
    json f;
    f["system"] = desc_.name;
    f["system-content-hash"] = systemContentHash(desc_);
    f["parameter"] = parameter_.name();
    f["from"] = o_.from;
    f["to"] = o_.to;
    f["values"] = o_.values;
    f["transient-periods"] = o_.transient_periods;
    f["sample-periods"] = o_.sample_periods;
    f["section"] = o_.section.name();
    f["direction"] = o_.up && o_.down ? "both" : o_.up ? "up" : "down";
    f["blocks"] = o_.blocks;
    const auto& s = o_.simulation;
    f["integrator"] = core::toString(s.integrator.kind);
    f["rtol"] = s.integrator.rtol;
    f["atol"] = s.integrator.atol;
    f["max-step"] = s.integrator.max_step;
    f["gap-tol"] = s.gap_tolerance;
    f["zeno-velocity-tol"] = s.zeno_velocity_tolerance;
    f["max-events-per-second"] = s.max_events_per_second;
    f["distinct-tol"] = o_.distinct_tolerance;
    return f;
  }

  void writeSummary(const BifurcationOutcome& out) const {
    json s;
    s["status"] = out.complete ? "complete" : out.interrupted ? "interrupted" : "incomplete";
    s["study"] = fingerprintJson();
    s["values_total"] = out.values_total;
    s["values_done"] = out.values_done;
    s["values_failed"] = out.values_failed;
    s["coordinate"] = coordinate_.name();
    json failed = json::array();
    for (const auto& [key, r] : done_)
      if (!r.ok)
        failed.push_back({{"direction", directionName(key.first)},
                          {"index", key.second},
                          {"parameter", valueAt(key.second)},
                          {"message", r.message}});
    s["failed"] = failed;
    // Per direction: the distinct section points per value (the settled period on the strobe).
    json dist = json::object();
    for (int d = 0; d < 2; ++d) {
      json a = json::array();
      for (const auto& [key, r] : done_)
        if (key.first == d) a.push_back({valueAt(key.second), r.ok ? r.distinct : -1});
      if (!a.empty()) dist[directionName(d)] = a;
    }
    s["distinct_points"] = dist;
    if (!o_.overlay.empty()) s["overlay"] = o_.overlay.string();
    nlohmann::json run;
    addProvenance(run, o_.command_line);
    s["run"] = json::parse(run.dump());
    writeFileAtomically(o_.out / "summary.json", s.dump(2) + "\n");
  }

  /// The column of samples.csv (1-based, gnuplot) holding the coordinate.
  [[nodiscard]] int coordinateColumn() const {
    const int f = desc_.dofs();
    switch (coordinate_.kind) {
      case SectionCoordinate::Q:
        return 7 + coordinate_.index;
      case SectionCoordinate::U:
        return 7 + f + coordinate_.index;
      case SectionCoordinate::Phase:
        return 6;
      case SectionCoordinate::Gamma:
        return 7 + 2 * f;
    }
    return 7;
  }

  void renderDiagram() const {
    bool overlay = false;
    if (!o_.overlay.empty()) {
      writeOverlay();
      overlay = true;
    }
    const std::string label = fmt::format(
        "{}{}", parameter_.name(), parameter_.unit().empty() ? "" : " [" + parameter_.unit() + "]");
    std::string s;
    s += "set datafile separator ','\nset termoption noenhanced\n";
    s += "set title " +
         gnuplotString(fmt::format("{}: {} section, {} after {} transient periods", desc_.name,
                                   o_.section.name(), coordinate_.name(), o_.transient_periods)) +
         " noenhanced\n";
    s += "set xlabel " + gnuplotString(label) + " noenhanced\n";
    s += "set ylabel " + gnuplotString(coordinate_.name()) + " noenhanced\n";
    s += "set key outside right top\nset grid\n";
    if (o_.from != o_.to)
      s += fmt::format("set xrange [{}:{}]\n", exact(std::min(o_.from, o_.to)),
                       exact(std::max(o_.from, o_.to)));
    const int col = coordinateColumn();
    std::string plot = "plot ";
    bool first = true;
    for (int d = 0; d < 2; ++d) {
      if ((d == 0 && !o_.up) || (d == 1 && !o_.down)) continue;
      plot += first ? "" : ", ";
      first = false;
      plot += fmt::format(
          "'samples.csv' every ::1 using ((strcol(1) eq '{}') ? $3 : NaN):{} with points pt {} "
          "ps {} lc rgb '{}' title '{} sweep'",
          directionName(d), col, d == 0 ? 7 : 6, d == 0 ? "0.25" : "0.45",
          d == 0 ? "#1f4e9c" : "#d9541e", directionName(d));
    }
    if (overlay) {
      plot +=
          ", 'overlay_stable.dat' using 1:2 with lines lw 2 dt 1 lc rgb 'black' title 'continued, "
          "stable', 'overlay_unstable.dat' using 1:2 with lines lw 1.5 dt 2 lc rgb 'black' title "
          "'continued, unstable'";
    }
    plot += "\n";
    s += "set terminal pngcairo size 1000,650\nset output 'diagram.png'\n" + plot;
    s += "set terminal svg size 1000,650\nset output 'diagram.svg'\n" + plot;
    runGnuplot(o_.out, "diagram", s);
  }

  void writeOverlay() const {
    const auto points = overlayBranches(o_.overlay, desc_, parameter_, o_.section, o_.simulation,
                                        o_.frequency_tolerance);
    const int f = desc_.dofs();
    std::string csv = "branch,point,parameter,period_multiple,stable,section_point,t,phase";
    for (int i = 0; i < f; ++i) csv += fmt::format(",q{}", i);
    for (int i = 0; i < f; ++i) csv += fmt::format(",u{}", i);
    if (o_.section.kind == SectionKind::Impact) csv += ",gamma";
    csv += "\n";
    for (const auto& p : points)
      for (std::size_t k = 0; k < p.section.size(); ++k) {
        const auto& s = p.section[k];
        csv += fmt::format("{},{},{},{},{},{},{},{}", p.branch, p.point, exact(p.parameter),
                           p.period_multiple, p.stable ? 1 : 0, k, exact(s.t), exact(s.phase));
        for (int i = 0; i < 2 * f; ++i) csv += fmt::format(",{}", exact(s.x(i)));
        if (o_.section.kind == SectionKind::Impact) csv += fmt::format(",{}", exact(s.gamma_minus));
        csv += "\n";
      }
    writeFileAtomically(o_.out / "overlay.csv", csv);
    // Lines: per branch and section point k, consecutive points of equal stability (a change
    // joins both pieces at the point where it happens), blank lines between pieces.
    std::string stable_dat, unstable_dat;
    for (std::size_t a = 0; a < points.size();) {
      std::size_t b = a;
      while (b < points.size() && points[b].branch == points[a].branch) ++b;
      std::size_t kmax = 0;
      for (std::size_t i = a; i < b; ++i) kmax = std::max(kmax, points[i].section.size());
      for (std::size_t k = 0; k < kmax; ++k) {
        std::string* cur = nullptr;
        std::optional<std::string> last;
        for (std::size_t i = a; i < b; ++i) {
          const auto& p = points[i];
          if (k >= p.section.size()) {
            if (cur) *cur += "\n";
            cur = nullptr;
            last.reset();
            continue;
          }
          const std::string xy = fmt::format("{},{}\n", exact(p.parameter),
                                             exact(p.section[k].coordinate(coordinate_, f)));
          std::string* want = p.stable ? &stable_dat : &unstable_dat;
          if (want != cur) {
            if (cur) *cur += xy + "\n";  // end the piece at the change
            *want += last ? *last : "";
            cur = want;
          }
          *cur += xy;
          last = xy;
        }
        if (cur) *cur += "\n";
      }
      a = b;
    }
    if (stable_dat.empty()) stable_dat = "nan,nan\n";
    if (unstable_dat.empty()) unstable_dat = "nan,nan\n";
    writeFileAtomically(o_.out / "overlay_stable.dat", stable_dat);
    writeFileAtomically(o_.out / "overlay_unstable.dat", unstable_dat);
  }

  const core::SystemDescription& desc_;
  const BifurcationOptions& o_;
  SystemParameter parameter_;
  SectionCoordinate coordinate_;
  Eigen::VectorXd start_;
  std::map<std::pair<int, int>, ValueRecord> done_;     // the root's finished values
  std::map<std::pair<int, int>, ValueRecord> resumed_;  // those done before this run (every rank)
  std::vector<Chain> chains_;                           // the chains with values left to do
  std::size_t total_ = 0, pending_ = 0;                 // values in the sweep, left to do
};

std::vector<std::string> splitCsv(const std::string& line) {
  std::vector<std::string> out;
  std::stringstream ss(line);
  std::string item;
  while (std::getline(ss, item, ',')) out.push_back(item);
  if (!line.empty() && line.back() == ',') out.emplace_back();
  return out;
}

}  // namespace

std::vector<std::string> bifurcationFiles() {
  std::vector<std::string> files{"study.json",          "samples.csv", "values.jsonl",
                                 "summary.json",        "overlay.csv", "overlay_stable.dat",
                                 "overlay_unstable.dat"};
  for (auto& f : figureFiles("diagram")) files.push_back(f);
  return files;
}

BifurcationOutcome runBifurcationDiagram(const core::SystemDescription& system,
                                         const BifurcationOptions& options) {
  Sweep sweep(system, options);
  return sweep.run();
}

std::vector<OverlayPoint> overlayBranches(const fs::path& path,
                                          const core::SystemDescription& system,
                                          const SystemParameter& parameter,
                                          const SectionChoice& section,
                                          const core::SimulationOptions& simulation,
                                          double frequency_tolerance) {
  std::ifstream in(path);
  if (!in) throw laws::InputError("bifurcation.overlay", path.string() + ": cannot be read");
  std::string line;
  if (!std::getline(in, line))
    throw laws::InputError("bifurcation.overlay", path.string() + ": empty");
  const auto head = splitCsv(line);
  auto column = [&](const std::string& name) {
    const auto it = std::find(head.begin(), head.end(), name);
    if (it == head.end())
      throw laws::InputError("bifurcation.overlay",
                             fmt::format("{}: no column '{}' (a branches.csv of impactkit "
                                         "continue has branch, point, parameter, "
                                         "period_multiple, stable, x_0..)",
                                         path.string(), name));
    return static_cast<std::size_t>(it - head.begin());
  };
  const int f = system.dofs();
  const std::size_t c_branch = column("branch"), c_point = column("point"),
                    c_param = column("parameter"), c_k = column("period_multiple"),
                    c_stable = column("stable");
  std::vector<std::size_t> c_x;
  for (int i = 0; i < 2 * f; ++i) c_x.push_back(column(fmt::format("x_{}", i)));
  std::vector<OverlayPoint> out;
  int number = 1;
  while (std::getline(in, line)) {
    ++number;
    if (line.empty()) continue;
    const auto cells = splitCsv(line);
    OverlayPoint p;
    Eigen::VectorXd x(2 * f);
    try {
      p.branch = std::stoi(cells.at(c_branch));
      p.point = std::stoi(cells.at(c_point));
      p.parameter = std::stod(cells.at(c_param));
      p.period_multiple = std::stoi(cells.at(c_k));
      const std::string st = cells.at(c_stable);
      p.stable = st == "1" || st == "true" || st == "yes" || st == "stable";
      for (int i = 0; i < 2 * f; ++i) x(i) = std::stod(cells.at(c_x[static_cast<std::size_t>(i)]));
    } catch (const std::exception&) {
      throw laws::InputError("bifurcation.overlay",
                             fmt::format("{}:{}: not a row of numbers", path.string(), number));
    }
    if (p.period_multiple < 1 || p.period_multiple > 1000)
      throw laws::InputError(
          "bifurcation.overlay",
          fmt::format("{}:{}: period_multiple out of range", path.string(), number));
    const auto sys = systemAtParameter(parameter, system, p.parameter, true);
    if (section.kind == SectionKind::Stroboscopic) {
      SectionSample s0;
      s0.x = x;
      p.section.push_back(s0);
      if (p.period_multiple > 1) {
        const auto run =
            runSection(sys, x, 0, p.period_multiple - 1, section, simulation, frequency_tolerance);
        for (const auto& s : run.samples) p.section.push_back(s);
      }
    } else {
      p.section = runSection(sys, x, 0, p.period_multiple, section, simulation, frequency_tolerance)
                      .samples;
    }
    out.push_back(std::move(p));
  }
  std::stable_sort(out.begin(), out.end(), [](const OverlayPoint& a, const OverlayPoint& b) {
    return std::tie(a.branch, a.point) < std::tie(b.branch, b.point);
  });
  return out;
}

}  // namespace impactkit::analysis
