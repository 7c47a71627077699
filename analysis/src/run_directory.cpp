#include "impactkit/analysis/run_directory.hpp"

#include <chrono>
#include <fstream>
#include <stdexcept>

#include "impactkit/analysis/figure.hpp"
#include "impactkit/analysis/run_report.hpp"
#include "impactkit/core/master_simulation.hpp"
#include "impactkit/laws/impact_law.hpp"

namespace impactkit::analysis {

RunOutcome runToDirectory(const core::LinearLagrangianSystem& system, const RunRequest& rq) {
  const bool has_master = rq.mode != RunMode::ObserveLog;
  const bool has_slave = rq.mode != RunMode::Simulate;
  if (has_master && !rq.master)
    throw std::invalid_argument("run: the master's initial state is missing");
  if (has_slave && !rq.slave)
    throw std::invalid_argument("run: the slave's initial state is missing");
  if (rq.mode == RunMode::ObserveLog && rq.log == nullptr)
    throw std::invalid_argument("run: no event log");
  std::error_code ec;
  std::filesystem::create_directories(rq.out_dir, ec);
  if (ec)
    throw std::runtime_error(rq.out_dir.string() + ": cannot create directory: " + ec.message());
  const auto csv_path = rq.out_dir / "trajectory.csv";
  std::ofstream csv(csv_path, std::ios::binary | std::ios::trunc);
  if (!csv) throw std::runtime_error(csv_path.string() + ": cannot open for writing");

  ObserverRecorder recorder(system, has_master, has_slave, &csv);
  core::RunHooks hooks;
  hooks.on_sample = [&recorder](const core::Sample& s) { recorder(s); };
  hooks.on_progress = rq.progress;
  RunOutcome out;
  const auto start = std::chrono::steady_clock::now();
  core::SimulationOptions options = rq.options;
  // V_at, q_m_at, ...: sample exactly at the report times whatever the grid.
  options.extra_output_times.insert(options.extra_output_times.end(), reportTimes().begin(),
                                    reportTimes().end());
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
  out.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  out.summary = recorder.finish();
  csv.close();
  if (!csv) throw std::runtime_error(csv_path.string() + ": write failed");

  RunReport report;
  report.command = rq.mode == RunMode::Simulate ? "simulate" : "observe";
  report.system = rq.system_label;
  report.slave_law = laws::toString(rq.slave_options.law.value_or(system.impactLaw().kind));
  report.events_from_file = rq.mode == RunMode::ObserveLog;
  report.wall_time_s = out.wall_time_s;
  core::SimulationOptions effective = rq.options;
  if (effective.integrator.max_step == 0.0)
    effective.integrator.max_step = core::automaticMaxStep(system);
  writeRunReport(rq.out_dir, system, out.result, out.summary, effective, report);
  if (rq.figure) {
    const FigureLayout layout = chooseLayout(system.dofs(), has_master, has_slave);
    renderFigure(rq.out_dir, recorder, layout, rq.system_label + ": " + report.command);
  }
  return out;
}

}  // namespace impactkit::analysis
