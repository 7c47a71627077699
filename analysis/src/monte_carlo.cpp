#include "impactkit/analysis/monte_carlo.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <random>
#include <set>

#include "impactkit/analysis/atomic_file.hpp"
#include "impactkit/analysis/gnuplot.hpp"
#include "impactkit/analysis/study_runner.hpp"
#include "impactkit/core/engine/ensemble_slaves.hpp"
#include "impactkit/core/engine/master_simulation.hpp"
#include "impactkit/core/io/system_file.hpp"
#include "impactkit/core/model/linear_lagrangian_system.hpp"
#include "monte_carlo_report.hpp"
#include "provenance.hpp"
#include "trial_store.hpp"

namespace impactkit::analysis {

int maxMonteCarloThreads() {
  return maxStudyThreads();
}

namespace {

using nlohmann::json;

// Random streams: 1 master parameters, 2 trial slaves, 3 pair slaves.
constexpr std::uint64_t kMasterStream = 1, kTrialStream = 2, kPairStream = 3;
// Below this fraction of V0 a V formed as a difference of two integrated states is dominated by
// their integration error, so the decay-rate fit ignores it.
constexpr double kRateFloor = 1e-14;
const std::vector<double> kCheckpoints = {1, 2, 5, 10, 20, 50, 100, 200, 500, 1000};

std::string timeKey(double t) {
  return fmt::format("{}", t);
}

// A reference's (q, u) at one grid index, or two nullptrs past its end.
using ReferenceState = std::pair<const Eigen::VectorXd*, const Eigen::VectorXd*>;

// The master of one group: its system, its (possibly modified) event log, its grid states.
struct MasterRun {
  std::unique_ptr<core::LinearLagrangianSystem> system;
  core::EventLog log;
  std::vector<Eigen::VectorXd> q, u;  // at grid index k (t = k dt_output)
  json params;
  std::string error;
  // The ensemble path: the master's knots and the plan of its slaves (which keeps pointers to
  // `system`; a MasterRun never moves, it lives behind a unique_ptr).
  core::EnsembleMaster ensemble_master;
  std::unique_ptr<core::EnsembleSlaves> ensemble;
};

// The largest block of trials a worker advances together on the ensemble path. A column's
// result does not depend on its block, so the block size changes no result.
constexpr std::size_t kMaxEnsembleBlock = 64;

void applyParameter(core::SystemDescription& d, const ParameterRange& p, double value) {
  if (p.key == "restitution") {
    d.impact_law.restitution.setConstant(value);
  } else if (p.key == "forcing_amplitude") {
    std::vector<core::Harmonic> terms = d.forcing.terms();
    for (auto& h : terms) h.amplitude *= value;
    d.forcing = core::HarmonicSignal(d.dofs(), std::move(terms));
  } else if (p.key == "forcing_omega") {
    std::vector<core::Harmonic> terms = d.forcing.terms();
    for (auto& h : terms) h.omega = value;
    d.forcing = core::HarmonicSignal(d.dofs(), std::move(terms));
  } else if (p.key == "damping_scale") {
    d.C *= value;
  } else {
    const bool is_q = p.key.rfind("master.q0.", 0) == 0;
    const int i = std::stoi(p.key.substr(10));
    if (!d.master)
      throw laws::InputError("monte_carlo.vary", p.key + ": the system has no master state");
    (is_q ? d.master->q0 : d.master->u0)(i) = value;
  }
}

// V along one slave run against a reference on the grid, and what a trial reports of it.
class EnergyTrack {
 public:
  EnergyTrack(double t_end, double dt, double sync_tolerance)
      : t_end_(t_end), dt_(dt), sync_tol_(sync_tolerance) {}

  void add(double t, double V) {
    // A trial whose V overflows (e.g. a box of 1e200 around the slave) is a failed trial with
    // the time in its message, never a synchronised one (Inf <= tol * Inf).
    if (!std::isfinite(V)) {
      throw core::SimulationError(
          fmt::format("V (eq. 47) is not finite at t = {:.17g}{}", t,
                      count_ == 0 ? " (the initial states are too far apart)" : ""));
    }
    if (count_ == 0) V0_ = V;
    if (count_ > 0 && V - prev_ > max_increase_) {
      max_increase_ = V - prev_;
      max_increase_t_ = t;
    }
    prev_ = V;
    ++count_;
    V_end_ = V;
    if (V > sync_tol_ * V0_) last_violation_t_ = t;
    for (double c : kCheckpoints) {
      if (std::abs(t - c) < 0.5 * dt_) at_[timeKey(c)] = V;
    }
    const double frac = t / t_end_ * (kEnvelopePoints - 1);
    const long k = std::lround(frac);
    if (std::abs(frac - static_cast<double>(k)) * t_end_ / (kEnvelopePoints - 1) < 0.5 * dt_ &&
        envelope_.size() == static_cast<std::size_t>(k)) {
      envelope_.push_back(V0_ > 0 ? V / V0_ : 0.0);
    }
    if (V0_ > 0 && V > kRateFloor * V0_) {
      all_.add(t, std::log(V));
      if (t >= 0.5 * t_end_) late_.add(t, std::log(V));
    }
  }

  void write(json& j) const {
    j["V0"] = V0_;
    j["V_at"] = at_;
    j["V_end"] = V_end_;
    j["max_V_increase"] = max_increase_;
    j["max_V_increase_relative"] = V0_ > 0 ? max_increase_ / V0_ : 0.0;
    j["max_V_increase_t"] = max_increase_t_;
    if (last_violation_t_ < 0) {
      j["sync_time"] = 0.0;
    } else if (last_violation_t_ + 0.5 * dt_ >= t_end_) {
      j["sync_time"] = nullptr;
    } else {
      j["sync_time"] = last_violation_t_ + dt_;
    }
    const auto& fit = late_.n >= 10 ? late_ : all_;
    if (fit.n >= 10) {
      j["rate"] = -fit.slope();
    } else {
      j["rate"] = nullptr;
    }
    j["V_envelope"] = envelope_;
  }

 private:
  using Fit = core::EnergyRateFit;  // least squares of log V = a + b t, as the ensemble fits
  double t_end_, dt_, sync_tol_;
  long count_ = 0;
  double V0_ = 0, prev_ = 0, V_end_ = 0, max_increase_ = 0, max_increase_t_ = 0;
  double last_violation_t_ = -1;
  json at_ = json::object();
  std::vector<double> envelope_;
  Fit late_, all_;
};
class Study final : public StudyUnits {
 public:
  Study(const core::SystemDescription& base, const MonteCarloOptions& o) : base_(base), o_(o) {
    validate();
    const int f = base_.dofs();
    tpm_ = o_.trials_per_master > 0 ? o_.trials_per_master
                                    : (o_.vary.empty() ? std::max(o_.trials, 1) : 1);
    groups_ = (o_.trials + tpm_ - 1) / tpm_;
    if (groups_ == 0) groups_ = 1;
    masters_.resize(static_cast<std::size_t>(groups_));
    flags_ = std::vector<std::once_flag>(static_cast<std::size_t>(groups_));
    remaining_.assign(static_cast<std::size_t>(groups_), 0);
    center_ = Eigen::VectorXd::Zero(2 * f);
    const auto& c = o_.center_on_master ? base_.master : base_.slave;
    if (c) {
      center_.head(f) = c->q0;
      center_.tail(f) = c->u0;
    }
    if (o_.path == MonteCarloPath::Ensemble) {
      // V is wanted at the grid instants the per-trial path picks for its checkpoints and its
      // envelope: found by walking the output grid (core's OutputSchedule: min(t_end, k dt) up to
      // t_end) with EnergyTrack's selection rules, once per study.
      const double dt = o_.simulation.dt_output;
      std::map<double, std::size_t> slot;  // grid instant -> index in requested_
      auto use = [&](double t) { slot.emplace(t, 0); };
      std::vector<double> at_checkpoint(kCheckpoints.size(), -1.0);
      for (long k = 0;; ++k) {
        const double t = std::min(o_.t_end, static_cast<double>(k) * dt);
        for (std::size_t c = 0; c < kCheckpoints.size(); ++c) {
          if (std::abs(t - kCheckpoints[c]) < 0.5 * dt) at_checkpoint[c] = t;  // the last one
        }
        const double frac = t / o_.t_end * (kEnvelopePoints - 1);
        const long e = std::lround(frac);
        if (std::abs(frac - static_cast<double>(e)) * o_.t_end / (kEnvelopePoints - 1) < 0.5 * dt &&
            envelope_times_.size() == static_cast<std::size_t>(e))
          envelope_times_.push_back(t);
        if (t >= o_.t_end) break;
      }
      for (std::size_t c = 0; c < kCheckpoints.size(); ++c) {
        if (at_checkpoint[c] >= 0) {
          checkpoint_times_.emplace_back(kCheckpoints[c], at_checkpoint[c]);
          use(at_checkpoint[c]);
        }
      }
      for (double t : envelope_times_) use(t);
      for (auto& [t, k] : slot) {
        k = requested_.size();
        requested_.push_back(t);
      }
      for (auto& [c, t] : checkpoint_times_) t = static_cast<double>(slot.at(t));
      for (double& t : envelope_times_) t = static_cast<double>(slot.at(t));
    }
  }

  MonteCarloOutcome run() {
    StudyRunnerOptions r = studyRunnerOptions(o_);
    r.results = "trials.jsonl";
    r.fingerprint = studyFingerprint(base_, o_, tpm_);
    r.files = monteCarloFiles();
    r.out_field = "monte_carlo.out";
    StudyRunner runner(std::move(r));
    const StudyRunStats stats = runner.run(*this);
    // The root aggregates; its outcome (or its failure) reaches every rank.
    MonteCarloOutcome outcome;
    const json end = runner.finish([&] {
      outcome = writeStudyReport(base_, o_, done_,
                                 {stats.wall_time_s, stats.threads, stats.ranks,
                                  o_.path == MonteCarloPath::Ensemble ? "ensemble" : "per_trial"});
      return json{{"trials_done", outcome.trials_done},
                  {"trials_failed", outcome.trials_failed},
                  {"complete", outcome.complete},
                  {"fraction_synchronized", outcome.fraction_synchronized}};
    });
    if (o_.distributor == nullptr) return outcome;
    outcome.trials_done = end["trials_done"];
    outcome.trials_failed = end["trials_failed"];
    outcome.complete = end["complete"];
    outcome.fraction_synchronized = end["fraction_synchronized"];
    outcome.ranks = stats.ranks;
    return outcome;
  }

  // StudyUnits: a unit is a chunk of the trials still to do (one trial or pair per trial; on the
  // ensemble path up to kMaxEnsembleBlock consecutive trials of one master); its records are the
  // lines of trials.jsonl, one per trial or pair.
  bool resumeLine(const std::string& text, const std::string& where) override {
    json j;
    try {
      j = json::parse(text);
    } catch (const json::exception&) {
      throw laws::InputError("monte_carlo.resume", where + ": not a JSON line");
    }
    if (!j.contains("kind") || !j.contains("index"))
      throw laws::InputError("monte_carlo.resume", where + ": missing kind/index");
    const int kind = j["kind"] == "pair" ? 1 : 0;
    const int index = j["index"];
    if (index < 0 || (kind == 0 && index >= o_.trials) || (kind == 1 && index >= o_.pairs)) {
      throw laws::InputError("monte_carlo.resume",
                             fmt::format("{}: {} {} is outside this study (trials/pairs differ?)",
                                         where, kind ? "pair" : "trial", index));
    }
    done_keys_.emplace(kind, index);
    done_.add({kind, index}, j);
    return true;
  }
  [[nodiscard]] std::string resumeState() const override {
    json keys = json::array();
    for (const auto& [kind, index] : done_keys_) keys.push_back({kind, index});
    return keys.dump();
  }
  void adoptResumeState(const std::string& state) override {
    for (const auto& k : json::parse(state)) done_keys_.emplace(k[0].get<int>(), k[1].get<int>());
  }
  std::size_t plan(int workers) override {
    for (int i = 0; i < o_.trials; ++i)
      if (!done_keys_.contains({0, i})) todo_.emplace_back(0, i);
    for (int p = 0; p < o_.pairs; ++p)
      if (!done_keys_.contains({1, p})) todo_.emplace_back(1, p);
    // What a worker takes at once: [begin, end) of todo_. Per trial: one entry. Ensemble: up to
    // kMaxEnsembleBlock consecutive trials of one master (small enough that every worker gets
    // several blocks); pairs always alone.
    const std::size_t block =
        o_.path == MonteCarloPath::Ensemble
            ? std::clamp<std::size_t>(todo_.size() / (4 * static_cast<std::size_t>(workers)), 1,
                                      kMaxEnsembleBlock)
            : 1;
    for (std::size_t b = 0; b < todo_.size();) {
      std::size_t e = b + 1;
      if (todo_[b].first == 0) {
        while (e < todo_.size() && e - b < block && todo_[e].first == 0 &&
               groupOf(0, todo_[e].second) == groupOf(0, todo_[b].second))
          ++e;
      }
      chunks_.emplace_back(b, e);
      b = e;
    }
    return chunks_.size();
  }
  [[nodiscard]] std::size_t pendingRecords() const override { return todo_.size(); }
  void assign(const std::vector<std::size_t>& mine) override {
    for (std::size_t c : mine)
      for (std::size_t k = chunks_[c].first; k < chunks_[c].second; ++k)
        ++remaining_[static_cast<std::size_t>(groupOf(todo_[k].first, todo_[k].second))];
  }
  bool run(std::size_t unit, const std::function<bool(StudyRecord)>& emit) override {
    const auto [b, e] = chunks_[unit];
    std::vector<json> lines;
    if (todo_[b].first == 1) {
      lines.push_back(runPair(todo_[b].second));
    } else if (o_.path == MonteCarloPath::Ensemble) {
      std::vector<int> indices;
      for (std::size_t k = b; k < e; ++k) indices.push_back(todo_[k].second);
      lines = runTrialBlock(indices);
    } else {
      lines.push_back(runTrial(todo_[b].second));
    }
    for (std::size_t k = b; k < e; ++k) {
      json& line = lines[k - b];
      std::string text = line.dump();  // before `line` is moved from
      (void)emit({std::move(text), "", std::move(line)});
      release(groupOf(todo_[k].first, todo_[k].second));
    }
    return true;
  }
  // Every (kind, index) is in trials.jsonl once: a record that is already there (read by
  // --resume, or written earlier in this run) is not appended again.
  bool accept(StudyRecord& record) override {
    const json* j = std::any_cast<json>(&record.payload);
    json parsed;
    if (j == nullptr) {  // from another rank
      parsed = json::parse(record.line);
      j = &parsed;
    }
    const int kind = (*j)["kind"] == "pair" ? 1 : 0;
    const int index = (*j)["index"];
    return done_.add({kind, index}, *j);
  }

 private:
  void validate() const {
    if (o_.trials < 1)
      throw laws::InputError("monte_carlo.trials", fmt::format("{} (must be >= 1)", o_.trials));
    const int max_threads = maxMonteCarloThreads();
    if (o_.threads < 0 || o_.threads > max_threads) {
      throw laws::InputError(
          "monte_carlo.threads",
          fmt::format("{} (must be 0 = one per hardware thread, or 1..{} = 4 x the {} "
                      "hardware threads)",
                      o_.threads, max_threads, max_threads / 4));
    }
    if (!(o_.t_end > 0) || !std::isfinite(o_.t_end))
      throw laws::InputError("monte_carlo.t_end", "must be a finite number > 0");
    if (o_.pairs < 0) throw laws::InputError("monte_carlo.pairs", "must be >= 0");
    if (!(o_.sync_tolerance > 0 && o_.sync_tolerance <= 1e-2)) {
      // V <= tol V0 with tol near 1 says nothing about synchronisation.
      throw laws::InputError("monte_carlo.sync_tolerance",
                             fmt::format("{:g} (must be in (0, 1e-2])", o_.sync_tolerance));
    }
    const std::size_t n = 2 * static_cast<std::size_t>(base_.dofs());
    if (!o_.box.empty() && o_.box.size() != n) {
      throw laws::InputError(
          "monte_carlo.box",
          fmt::format("{} intervals for {} state components (q then u)", o_.box.size(), n));
    }
    if (!o_.sigma.empty() && o_.sigma.size() != n) {
      throw laws::InputError(
          "monte_carlo.sigma",
          fmt::format("{} sigmas for {} state components (q then u)", o_.sigma.size(), n));
    }
    for (const auto& [lo, hi] : o_.box) {
      if (!(lo <= hi)) throw laws::InputError("monte_carlo.box", "an interval has lo > hi");
    }
    for (double s : o_.sigma) {
      if (!(s >= 0)) throw laws::InputError("monte_carlo.sigma", "sigmas must be >= 0");
    }
    if (!base_.master)
      throw laws::InputError("system", "a Monte-Carlo study needs a master initial state");
    if (o_.control == NegativeControl::HoldClosed &&
        (o_.hold_contact < 0 || o_.hold_contact >= base_.contacts())) {
      throw laws::InputError(
          "monte_carlo.hold_contact",
          "hold-closed: contact " + std::to_string(o_.hold_contact) + " does not exist");
    }
    core::validateSimulationOptions(o_.simulation);
    if (o_.path == MonteCarloPath::Ensemble &&
        o_.simulation.integrator.kind == core::IntegratorKind::TimeStep) {
      throw laws::InputError("monte_carlo.path",
                             "the ensemble needs the exact or the cvode integrator for the master "
                             "(the time stepper runs per trial)");
    }
  }

  [[nodiscard]] int groupOf(int kind, int index) const {
    return kind == 0 ? index / tpm_ : index % groups_;
  }

  const MasterRun& master(int g) {
    std::call_once(flags_[static_cast<std::size_t>(g)], [&] {
      auto run = std::make_unique<MasterRun>();
      core::SystemDescription d = base_;
      std::mt19937_64 rng(streamSeed(o_.seed, kMasterStream, static_cast<std::uint64_t>(g)));
      run->params = json::object();
      for (const auto& p : o_.vary) {
        const double v = std::uniform_real_distribution<double>(p.lo, p.hi)(rng);
        applyParameter(d, p, v);
        run->params[p.key] = v;
      }
      try {
        run->system = std::make_unique<core::LinearLagrangianSystem>(d);
        if (o_.path == MonteCarloPath::Ensemble) {
          run->ensemble_master =
              core::recordEnsembleMaster(*run->system, *d.master, o_.t_end, o_.simulation);
          run->log =
              o_.control == NegativeControl::HoldClosed
                  ? core::heldClosedFrom(run->ensemble_master.log, o_.hold_contact, o_.hold_from)
                  : run->ensemble_master.log;
          core::EnsembleOptions eo;
          eo.requested_times = requested_;
          eo.sync_tolerance = o_.sync_tolerance;
          eo.rate_floor = kRateFloor;
          eo.slave = slaveOptions();
          eo.simulation = o_.simulation;
          run->ensemble = std::make_unique<core::EnsembleSlaves>(*run->system, run->ensemble_master,
                                                                 run->log, o_.t_end, std::move(eo));
          const std::lock_guard<std::mutex> lock(master_mutex_);
          masters_[static_cast<std::size_t>(g)] = std::move(run);
          return;
        }
        core::RunHooks hooks;
        hooks.on_sample = [&](const core::Sample& s) {
          if (s.kind != core::SampleKind::Grid) return;
          run->q.push_back(s.q_m);
          run->u.push_back(s.u_m);
        };
        auto result = core::simulateMaster(*run->system, *d.master, o_.t_end, o_.simulation, hooks);
        run->log = o_.control == NegativeControl::HoldClosed
                       ? core::heldClosedFrom(result.log, o_.hold_contact, o_.hold_from)
                       : std::move(result.log);
      } catch (const std::exception& e) {
        run->error = std::string("master: ") + e.what();
      }
      const std::lock_guard<std::mutex> lock(master_mutex_);
      masters_[static_cast<std::size_t>(g)] = std::move(run);
    });
    const std::lock_guard<std::mutex> lock(master_mutex_);
    return *masters_[static_cast<std::size_t>(g)];
  }

  void release(int g) {
    const std::lock_guard<std::mutex> lock(master_mutex_);
    if (--remaining_[static_cast<std::size_t>(g)] == 0)
      masters_[static_cast<std::size_t>(g)].reset();
  }

  [[nodiscard]] Eigen::VectorXd drawSlave(std::mt19937_64& rng) const {
    Eigen::VectorXd x = center_;
    for (Eigen::Index k = 0; k < x.size(); ++k) {
      if (!o_.box.empty()) {
        const auto [lo, hi] = o_.box[static_cast<std::size_t>(k)];
        x(k) += std::uniform_real_distribution<double>(lo, hi)(rng);
      } else if (!o_.sigma.empty()) {
        x(k) +=
            std::normal_distribution<double>(0.0, 1.0)(rng) * o_.sigma[static_cast<std::size_t>(k)];
      }
    }
    return x;
  }

  [[nodiscard]] core::SlaveOptions slaveOptions() const {
    core::SlaveOptions s;
    if (o_.control == NegativeControl::NewtonSlave) s.law = laws::ImpactLawKind::Newton;
    return s;
  }

  // Runs one slave from x0 and feeds V against `reference(k)` (grid index k: the reference's
  // (q, u) there, or nullptr past its end) into track.
  template <class Reference>
  core::SimulationResult runSlave(const MasterRun& m, const Eigen::VectorXd& x0, EnergyTrack& track,
                                  Reference reference) const {
    const int f = base_.dofs();
    const core::InitialState init{x0.head(f), x0.tail(f)};
    core::RunHooks hooks;
    const double dt = o_.simulation.dt_output;
    // Called at every grid sample (20,000 per 200 s trial at the default grid): the error lives
    // in buffers of this trial, so the hook allocates nothing.
    Eigen::VectorXd dq(f), du(f);
    hooks.on_sample = [&](const core::Sample& s) {
      if (s.kind != core::SampleKind::Grid) return;
      const auto k = static_cast<std::size_t>(std::llround(s.t / dt));
      const auto [q_ref, u_ref] = reference(k);
      if (q_ref == nullptr) return;
      dq.noalias() = *q_ref - s.q_s;
      du.noalias() = *u_ref - s.u_s;
      track.add(s.t, m.system->incrementalEnergy(dq, du));
    };
    return core::simulateSlave(*m.system, m.log, init, o_.t_end, o_.simulation, slaveOptions(),
                               hooks);
  }

  // One line of trials.jsonl: kind, index, master group, what `body` adds, status and wall time.
  // A failing trial is recorded with its message, never thrown.
  template <class Body>
  json recordRun(const char* kind, int index, Body body) {
    const auto start = std::chrono::steady_clock::now();
    json j;
    j["kind"] = kind;
    j["index"] = index;
    const int g = groupOf(std::string(kind) == "pair" ? 1 : 0, index);
    j["master"] = g;
    try {
      body(j, g);
      j["status"] = "ok";
    } catch (const std::exception& e) {
      j["status"] = "error";
      j["message"] = e.what();
    }
    j["wall_time_s"] =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return j;
  }

  json runTrial(int index) {
    return recordRun("trial", index, [&](json& j, int g) {
      std::mt19937_64 rng(streamSeed(o_.seed, kTrialStream, static_cast<std::uint64_t>(index)));
      const Eigen::VectorXd x0 = drawSlave(rng);
      const int f = base_.dofs();
      j["slave_q0"] = vectorJson(x0.head(f));
      j["slave_u0"] = vectorJson(x0.tail(f));
      const MasterRun& m = master(g);
      j["params"] = m.params;
      if (!m.error.empty()) throw std::runtime_error(m.error);
      EnergyTrack track(o_.t_end, o_.simulation.dt_output, o_.sync_tolerance);
      const auto result = runSlave(m, x0, track, [&](std::size_t k) -> ReferenceState {
        if (k >= m.q.size()) return {nullptr, nullptr};
        return {&m.q[k], &m.u[k]};
      });
      track.write(j);
      j["impacts"] = result.slave.impacts;
      j["inadmissible_impacts"] = result.slave.inadmissible_impacts;
    });
  }

  // The ensemble path: the trials `indices` (consecutive, one master) as one column block, one
  // line each with the fields of runTrial (V on the same output grid, fed to EnergyTrack).
  std::vector<json> runTrialBlock(const std::vector<int>& indices) {
    const auto start = std::chrono::steady_clock::now();
    const int f = base_.dofs();
    const int g = groupOf(0, indices.front());
    const auto n = static_cast<Eigen::Index>(indices.size());
    std::vector<json> lines(indices.size());
    Eigen::MatrixXd x0(2 * f, n);
    for (Eigen::Index c = 0; c < n; ++c) {
      const int index = indices[static_cast<std::size_t>(c)];
      std::mt19937_64 rng(streamSeed(o_.seed, kTrialStream, static_cast<std::uint64_t>(index)));
      x0.col(c) = drawSlave(rng);
      json& j = lines[static_cast<std::size_t>(c)];
      j["kind"] = "trial";
      j["index"] = index;
      j["master"] = g;
      j["slave_q0"] = vectorJson(x0.col(c).head(f));
      j["slave_u0"] = vectorJson(x0.col(c).tail(f));
    }
    std::string block_error;
    std::vector<core::EnsembleSlaveResult> results;
    try {
      const MasterRun& m = master(g);
      for (auto& j : lines) j["params"] = m.params;
      if (!m.error.empty()) throw std::runtime_error(m.error);
      results = m.ensemble->run(x0);
    } catch (const std::exception& e) {
      block_error = e.what();
    }
    const double wall =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() /
        static_cast<double>(n);
    for (std::size_t c = 0; c < lines.size(); ++c) {
      json& j = lines[c];
      try {
        if (!block_error.empty()) throw std::runtime_error(block_error);
        const auto& r = results[c];
        // A non-finite V0 fails with the per-trial path's message (EnergyTrack's).
        if (!std::isfinite(r.V0)) EnergyTrack(o_.t_end, 1.0, 1.0).add(0.0, r.V0);
        if (!r.error.empty()) throw core::SimulationError(r.error);
        writeEnsembleTrack(r, j);
        j["impacts"] = r.report.impacts;
        j["inadmissible_impacts"] = r.report.inadmissible_impacts;
        j["status"] = "ok";
      } catch (const std::exception& e) {
        j["status"] = "error";
        j["message"] = e.what();
      }
      j["wall_time_s"] = wall;
    }
    return lines;
  }

  // The energy fields of runTrial's line from an ensemble result. V0, V_at, V_end, V_envelope:
  // V at the same grid instants. sync_time: the grid definition from the exact crossing t*
  // (floor(t*/dt) dt + dt; null when that grid time is the last one). rate: the same fit rule
  // over the requested instants (checkpoints and envelope) instead of every grid instant.
  // max_V_increase: over the plan's evaluations (instants, left and right limits, clutches).
  void writeEnsembleTrack(const core::EnsembleSlaveResult& r, json& j) const {
    const double dt = o_.simulation.dt_output;
    j["V0"] = r.V0;
    json at = json::object();
    for (const auto& [c, k] : checkpoint_times_)
      at[timeKey(c)] = r.V_at[static_cast<std::size_t>(k)];
    j["V_at"] = std::move(at);
    j["V_end"] = r.V_end;
    j["max_V_increase"] = r.max_V_increase;
    j["max_V_increase_relative"] = r.V0 > 0 ? r.max_V_increase / r.V0 : 0.0;
    j["max_V_increase_t"] = r.max_V_increase_t;
    if (std::isnan(r.sync_time)) {
      j["sync_time"] = nullptr;
    } else if (r.sync_time <= 0.0) {
      j["sync_time"] = 0.0;
    } else {
      const double last_violation = std::floor(r.sync_time / dt) * dt;
      if (last_violation + 0.5 * dt >= o_.t_end) {
        j["sync_time"] = nullptr;
      } else {
        j["sync_time"] = last_violation + dt;
      }
    }
    const double rate = r.rate();
    if (std::isfinite(rate)) {
      j["rate"] = rate;
    } else {
      j["rate"] = nullptr;
    }
    std::vector<double> envelope;
    envelope.reserve(envelope_times_.size());
    for (double k : envelope_times_) {
      const double V = r.V_at[static_cast<std::size_t>(k)];
      envelope.push_back(r.V0 > 0 ? V / r.V0 : 0.0);
    }
    j["V_envelope"] = envelope;
  }

  // Two slaves under the same chi: the first one's grid states are the reference of the second.
  json runPair(int index) {
    return recordRun("pair", index, [&](json& j, int g) {
      std::mt19937_64 rng(streamSeed(o_.seed, kPairStream, static_cast<std::uint64_t>(index)));
      const Eigen::VectorXd xa = drawSlave(rng), xb = drawSlave(rng);
      const MasterRun& m = master(g);
      if (!m.error.empty()) throw std::runtime_error(m.error);
      std::vector<Eigen::VectorXd> qa, ua;
      {  // slave a, recording its grid states
        const int f = base_.dofs();
        core::RunHooks hooks;
        hooks.on_sample = [&](const core::Sample& s) {
          if (s.kind != core::SampleKind::Grid) return;
          qa.push_back(s.q_s);
          ua.push_back(s.u_s);
        };
        (void)core::simulateSlave(*m.system, m.log, {xa.head(f), xa.tail(f)}, o_.t_end,
                                  o_.simulation, slaveOptions(), hooks);
      }
      EnergyTrack track(o_.t_end, o_.simulation.dt_output, o_.sync_tolerance);
      (void)runSlave(m, xb, track, [&](std::size_t k) -> ReferenceState {
        if (k >= qa.size()) return {nullptr, nullptr};
        return {&qa[k], &ua[k]};
      });
      track.write(j);
    });
  }

  core::SystemDescription base_;
  MonteCarloOptions o_;
  int tpm_ = 1, groups_ = 1;
  Eigen::VectorXd center_;
  // The ensemble path: the requested instants (sorted grid instants), the checkpoints with the
  // index of their instant there, the envelope's indices there.
  std::vector<double> requested_;
  std::vector<std::pair<double, double>> checkpoint_times_;
  std::vector<double> envelope_times_;
  std::vector<std::unique_ptr<MasterRun>> masters_;
  std::vector<std::once_flag> flags_;
  std::vector<int> remaining_;
  std::mutex master_mutex_;
  // The runner's side: what is finished ((kind, index) -> digest, the root's), the keys done
  // before this run (every rank), the trials and pairs still to do and their chunks.
  FinishedTrials done_;
  std::set<std::pair<int, int>> done_keys_;
  std::vector<std::pair<int, int>> todo_;
  std::vector<std::pair<std::size_t, std::size_t>> chunks_;
};

}  // namespace

std::vector<std::string> monteCarloFiles() {
  std::vector<std::string> files{
      "study.json",   "trials.jsonl",   "summary.json",   "report.md",    "sync_times.dat",
      "envelope.dat", "sync_times.png", "sync_times.svg", "envelope.png", "envelope.svg"};
  for (auto& f : figureFiles("figures")) files.push_back(std::move(f));
  return files;
}

ParameterRange parseParameterRange(const std::string& text, int dofs) {
  const auto eq = text.find('=');
  const auto colon = text.find(':', eq == std::string::npos ? 0 : eq);
  if (eq == std::string::npos || colon == std::string::npos) {
    throw laws::InputError("monte_carlo.vary", "'" + text + "' is not KEY=lo:hi");
  }
  ParameterRange p;
  p.key = text.substr(0, eq);
  try {
    std::size_t used = 0;
    const std::string lo = text.substr(eq + 1, colon - eq - 1), hi = text.substr(colon + 1);
    p.lo = std::stod(lo, &used);
    if (used != lo.size()) throw std::invalid_argument("");
    p.hi = std::stod(hi, &used);
    if (used != hi.size()) throw std::invalid_argument("");
  } catch (const std::exception&) {
    throw laws::InputError("monte_carlo.vary", "'" + text + "': bounds are not numbers");
  }
  if (!(p.lo <= p.hi) || !std::isfinite(p.lo) || !std::isfinite(p.hi)) {
    throw laws::InputError("monte_carlo.vary", "'" + text + "': need finite lo <= hi");
  }
  const bool simple = p.key == "restitution" || p.key == "forcing_amplitude" ||
                      p.key == "forcing_omega" || p.key == "damping_scale";
  if (!simple) {
    const bool q = p.key.rfind("master.q0.", 0) == 0, u = p.key.rfind("master.u0.", 0) == 0;
    int i = -1;
    if (q || u) {
      try {
        std::size_t used = 0;
        i = std::stoi(p.key.substr(10), &used);
        if (used != p.key.size() - 10) i = -1;
      } catch (const std::exception&) {
        i = -1;
      }
    }
    if (i < 0 || i >= dofs) {
      throw laws::InputError("monte_carlo.vary",
                             "unknown key '" + p.key +
                                 "' (known: restitution, forcing_amplitude, forcing_omega, "
                                 "damping_scale, master.q0.I, master.u0.I)");
    }
  }
  if (p.key == "restitution" && (p.lo < 0 || p.hi > 1))
    throw laws::InputError("monte_carlo.vary", "restitution: range must lie in [0, 1]");
  if ((p.key == "damping_scale" || p.key == "forcing_omega") && p.lo <= 0) {
    throw laws::InputError("monte_carlo.vary", p.key + ": range must be positive");
  }
  return p;
}

std::uint64_t streamSeed(std::uint64_t seed, std::uint64_t stream, std::uint64_t index) {
  // SplitMix64 (Steele, Lea, Flood 2014) over a combination of the three words.
  std::uint64_t z = seed * 0x9E3779B97F4A7C15ULL ^
                    (stream + 0xD1B54A32D192ED03ULL) * 0xBF58476D1CE4E5B9ULL ^
                    (index + 1) * 0x94D049BB133111EBULL;
  for (int r = 0; r < 2; ++r) {
    z += 0x9E3779B97F4A7C15ULL;
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
    z ^= z >> 31;
  }
  return z;
}

std::pair<double, double> wilsonInterval(int k, int n, double z) {
  if (n <= 0) return {0.0, 1.0};
  const double p = static_cast<double>(k) / n, z2 = z * z, nn = n;
  const double centre = (p + z2 / (2 * nn)) / (1 + z2 / nn);
  const double half = z * std::sqrt(p * (1 - p) / nn + z2 / (4 * nn * nn)) / (1 + z2 / nn);
  return {std::max(0.0, centre - half), std::min(1.0, centre + half)};
}

MonteCarloOutcome runMonteCarlo(const core::SystemDescription& system,
                                const MonteCarloOptions& options) {
  Study study(system, options);
  return study.run();
}

}  // namespace impactkit::analysis
