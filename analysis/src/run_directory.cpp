#include "impactkit/analysis/run_directory.hpp"

#include <fmt/format.h>

#include <chrono>
#include <cmath>
#include <deque>
#include <fstream>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "impactkit/analysis/atomic_file.hpp"
#include "impactkit/analysis/figure.hpp"
#include "impactkit/analysis/run_report.hpp"
#include "impactkit/core/engine/master_simulation.hpp"
#include "impactkit/laws/impact_law.hpp"
#include "run_report_json.hpp"

namespace impactkit::analysis {

namespace {

// Thrown through the engine by the sample sink when RunRequest::stop is set. Not a
// std::exception, so that nothing on the way mistakes it for a failure.
struct StopRequested {};

bool finiteSample(const core::Sample& s) {
  return std::isfinite(s.t) && s.q_m.allFinite() && s.u_m.allFinite() && s.q_s.allFinite() &&
         s.u_s.allFinite() && s.e.allFinite() && s.v.allFinite();
}

std::string vectorText(const Eigen::VectorXd& x) {
  std::string out = "(";
  for (Eigen::Index i = 0; i < x.size(); ++i) out += fmt::format("{}{:.17g}", i ? ", " : "", x(i));
  return out + ")";
}

/// "t = ..: q_m = (..), u_m = (..)[, q_s = (..), u_s = (..)]", or "none" before the first sample.
std::string stateText(const core::Sample& s, long samples) {
  if (samples == 0) return "none (no sample was taken)";
  std::string out = fmt::format("t = {:.17g}", s.t);
  if (s.q_m.size() > 0) out += ": q_m = " + vectorText(s.q_m) + ", u_m = " + vectorText(s.u_m);
  if (s.q_s.size() > 0) {
    out += (s.q_m.size() > 0 ? ", " : ": ");
    out += "q_s = " + vectorText(s.q_s) + ", u_s = " + vectorText(s.u_s);
  }
  return out;
}

/// summary.json of a run that stopped before t_end: the fields the recorder collected up to the
/// last good sample (V, the states at the report times reached, the options), the state at
/// t_reached as *_end, and no field that needs the engine's result (event counts, CVODE
/// statistics), which a failed run does not return.
std::string stoppedSummaryJson(const core::LinearLagrangianSystem& system,
                               const core::Sample& last_good, long samples,
                               const ObserverSummary& summary,
                               const core::SimulationOptions& options, const RunReport& report,
                               double t_end, const std::string& status, const std::string& error,
                               long events_streamed) {
  core::SimulationResult partial;
  partial.t_end = samples > 0 ? last_good.t : 0.0;
  partial.log = core::EventLog(system.contacts());
  partial.final_state = last_good;
  auto j = summaryValue(system, partial, summary, options, report);
  for (const char* lost :
       {"impacts_per_contact", "closures_per_contact", "accumulations", "first_impacts", "cvode",
        "events", "max_position_projection", "max_velocity_projection"}) {
    j.erase(lost);
  }
  if (j.contains("slave")) {
    // Only what the request says; the slave's counters are part of the lost result.
    const nlohmann::json slave = {{"law", report.slave_law},
                                  {"events_from_file", report.events_from_file}};
    j["slave"] = slave;
  }
  if (samples == 0) {
    for (const char* none : {"q_m_end", "u_m_end", "q_s_end", "u_s_end", "V0", "V_end"}) {
      if (j.contains(none)) j[none] = nullptr;
    }
  }
  j["status"] = status;
  j["error"] = error;
  j["t_end"] = t_end;
  j["t_reached"] = samples > 0 ? nlohmann::json(last_good.t) : nlohmann::json();
  j["samples"] = samples;
  j["events_streamed"] = events_streamed;  // the lines of events.csv
  return j.dump(2) + "\n";
}

/// "; partial output in DIR (summary.json status S)" of a stopped run's message, "" in memory.
std::string partialOutput(const RunRequest& rq, const char* status) {
  if (rq.out_dir.empty()) return "";
  return fmt::format("; partial output in {} (summary.json status {})", rq.out_dir.string(),
                     status);
}

}  // namespace

std::vector<std::string> runDirectoryFiles() {
  std::vector<std::string> files{"trajectory.csv", "events.csv", "summary.json"};
  for (auto& f : figureFiles("figure")) files.push_back(std::move(f));
  return files;
}

RunOutcome runToDirectory(const core::LinearLagrangianSystem& system, const RunRequest& rq) {
  const bool has_master = rq.mode != RunMode::ObserveLog;
  const bool has_slave = rq.mode != RunMode::Simulate;
  if (has_master && !rq.master)
    throw laws::InputError("run", "the master's initial state is missing");
  if (has_slave && !rq.slave) throw laws::InputError("run", "the slave's initial state is missing");
  if (rq.mode == RunMode::ObserveLog && rq.log == nullptr)
    throw laws::InputError("run", "no event log");
  // No directory: a run in memory (RunRequest::out_dir), no file is touched.
  const bool files = !rq.out_dir.empty();
  // The run owns its directory: no file of an earlier run stays beside this run's (a figure of
  // another system, the summary of a run that got further), also when this run fails.
  if (files) prepareOutputDirectory(rq.out_dir, runDirectoryFiles());
  const auto csv_path = rq.out_dir / "trajectory.csv";
  std::ofstream csv;
  if (files) {
    csv.open(csv_path, std::ios::binary | std::ios::trunc);
    if (!csv) throw core::IoError(csv_path.string() + ": cannot open for writing");
  }

  // events.csv is streamed in whole lines as the engine resolves each event instant, so that a
  // run that stops early keeps the events it had (and no stale file of an earlier run stays).
  // Like trajectory.csv it goes out in blocks of complete lines (one write per 64 KiB, not one
  // per event), and whatever is pending is written when the run stops.
  const auto events_path = rq.out_dir / "events.csv";
  std::ofstream events_csv;
  if (files) {
    events_csv.open(events_path, std::ios::binary | std::ios::trunc);
    if (!events_csv) throw core::IoError(events_path.string() + ": cannot open for writing");
  }
  std::string events_pending = core::EventLog::csvHeader();
  long events_streamed = 0;
  auto flushEvents = [&] {
    if (files) events_csv << events_pending << std::flush;
    events_pending.clear();
  };
  // An observer's master runs ahead of the samples (the replay engine follows it): an event is
  // released to events.csv once a sample has reached its instant, so that a stopped run's
  // events.csv ends where its trajectory.csv does.
  std::deque<core::Event> events_ahead;
  auto releaseEvents = [&](double t) {
    while (!events_ahead.empty() && events_ahead.front().t <= t) {
      events_pending += core::EventLog::csvLine(events_ahead.front());
      events_ahead.pop_front();
      ++events_streamed;
    }
    if (events_pending.size() > (1u << 16)) flushEvents();
  };

  ObserverRecorder recorder(system, has_master, has_slave, files ? &csv : nullptr);
  recorder.collect(rq.table);
  // The last sample that passed the NaN/Inf check (same sizes every time: no allocation after
  // the first copy).
  core::Sample last_good;
  long good_samples = 0;
  core::RunHooks hooks;
  hooks.on_sample = [&](const core::Sample& s) {
    if (rq.stop != nullptr && rq.stop->load(std::memory_order_relaxed)) throw StopRequested{};
    if (!finiteSample(s)) {
      throw core::SimulationError(fmt::format("non-finite state (NaN or Inf) at t = {:.17g}", s.t));
    }
    recorder(s);
    last_good = s;
    ++good_samples;
    releaseEvents(s.t);
  };
  hooks.on_progress = rq.progress;
  hooks.on_event = [&](const core::Event& e) { events_ahead.push_back(e); };
  // Between samples too: a large system's first step is one CVode call of many steps.
  hooks.stop = rq.stop;
  RunOutcome out;
  const auto start = std::chrono::steady_clock::now();
  core::SimulationOptions options = rq.options;
  // V_at, q_m_at, ...: sample exactly at the report times whatever the grid.
  options.extra_output_times.insert(options.extra_output_times.end(), reportTimes().begin(),
                                    reportTimes().end());
  RunReport report;
  report.command = rq.mode == RunMode::Simulate ? "simulate" : "observe";
  report.system = rq.system_label;
  report.slave_law = laws::toString(rq.slave_options.law.value_or(system.impactLaw().kind));
  report.events_from_file = rq.mode == RunMode::ObserveLog;
  report.gating = rq.slave_options.gating;
  report.latency_compensation = rq.latency_compensation;
  core::SimulationOptions effective = rq.options;
  if (effective.integrator.max_step == 0.0)
    effective.integrator.max_step = core::automaticMaxStep(system);

  // A run that stops early: keep the whole lines written so far (trajectory.csv, events.csv up
  // to the last sample), write the partial summary atomically, rethrow.
  auto stopped = [&](const std::string& status, const std::string& error) {
    out.wall_time_s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    report.wall_time_s = out.wall_time_s;
    std::string note;
    try {
      const ObserverSummary summary = recorder.finish();
      csv.close();
      if (good_samples > 0) releaseEvents(last_good.t);
      flushEvents();
      events_csv.close();
      out.summary_json = stoppedSummaryJson(system, last_good, good_samples, summary, effective,
                                            report, rq.t_end, status, error, events_streamed);
      if (files) writeFileAtomically(rq.out_dir / "summary.json", out.summary_json);
    } catch (const std::exception& e) {
      note = fmt::format("; summary.json not written: {}", e.what());
    }
    return note;
  };
  auto interrupted = [&] {
    const std::string note = stopped("interrupted", "interrupted");
    throw RunInterrupted(
        fmt::format("{} interrupted; last good state {}{}{}", report.command,
                    stateText(last_good, good_samples), partialOutput(rq, "interrupted"), note),
        good_samples > 0 ? last_good.t : 0.0);
  };
  try {
    switch (rq.mode) {
      case RunMode::Simulate:
        out.result = core::simulateMaster(system, *rq.master, rq.t_end, options, hooks);
        break;
      case RunMode::Observe:
        out.result = core::simulateObserver(system, *rq.master, *rq.slave, rq.t_end, options,
                                            rq.slave_options, hooks);
        break;
      case RunMode::ObserveLog:
        out.result = core::simulateSlave(system, *rq.log, *rq.slave, rq.t_end, options,
                                         rq.slave_options, hooks);
        break;
    }
  } catch (const StopRequested&) {
    interrupted();
  } catch (const core::RunStopped&) {  // inside the integrator, between samples (RunHooks::stop)
    interrupted();
  } catch (const std::invalid_argument&) {
    throw;  // bad input the engine found before running: nothing to keep
  } catch (const core::IoError&) {
    throw;  // an output file cannot be written: not a numerical failure
  } catch (const std::exception& e) {
    const std::string error = e.what();
    const std::string note = stopped("incomplete", error);
    throw RunFailed(
        fmt::format("{}; last good state {}{}{}", error, stateText(last_good, good_samples),
                    partialOutput(rq, "incomplete"), note),
        good_samples > 0 ? last_good.t : 0.0);
  }
  out.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  out.summary = recorder.finish();
  csv.close();
  if (files && !csv) throw core::IoError(csv_path.string() + ": write failed");

  report.wall_time_s = out.wall_time_s;
  // writeRunReport's two files, with "status": "complete" so that every summary.json says
  // whether its run reached t_end.
  // The whole log (for a slave replaying a log, also its entries after t_end), over the
  // streamed copy.
  events_csv.close();
  if (files) writeFileAtomically(events_path, out.result.log.toCsv());
  auto summary_json = summaryValue(system, out.result, out.summary, effective, report);
  summary_json["status"] = "complete";
  out.summary_json = summary_json.dump(2) + "\n";
  if (!files) return out;
  if (rq.slave_options.gating.kind != core::GatingKind::None)
    writeFileAtomically(rq.out_dir / "gate.csv", gateCsv(out.result.slave));
  writeFileAtomically(rq.out_dir / "summary.json", out.summary_json);
  if (rq.figure) {
    const FigureLayout layout = chooseLayout(system.dofs(), has_master, has_slave);
    // The system's own name (any text: figureScript quotes it for gnuplot), else the label.
    const std::string who = system.name().empty() ? rq.system_label : system.name();
    renderFigure(rq.out_dir, system, recorder, layout, who + ": " + report.command);
  }
  return out;
}

}  // namespace impactkit::analysis
