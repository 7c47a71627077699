#include "run_options.hpp"

#include <chrono>
#include <cmath>
#include <iostream>
#include <memory>

#include "impactkit/analysis/run_estimate.hpp"
#include "impactkit/analysis/run_setup.hpp"

namespace impactkit::cli {

void RunOptions::addOptions(CLI::App& cmd) {
  source.addOptions(cmd);
  cmd.add_option("--t-end", t_end, "Simulated time horizon [s]")->required();
  cmd.add_option("--out", out_dir,
                 "Output directory (trajectory.csv, events.csv, summary.json, figure.png/svg)")
      ->required();
  cmd.add_option("--integrator", integrator,
                 "Integrator: cvode | exact (closed-form flow of each mode) | timestep "
                 "(fixed-step time stepping, --step, --scheme)")
      ->capture_default_str();
  cmd.add_option("--step", sim.integrator.time_stepping.step,
                 "Time-stepper step h [s] (--integrator timestep)")
      ->capture_default_str();
  cmd.add_option("--scheme", scheme,
                 "Time-stepping scheme: v-preserving (V non-increasing at every step) | "
                 "moreau-jean (theta method, --theta)")
      ->capture_default_str();
  cmd.add_option("--theta", sim.integrator.time_stepping.theta,
                 "Moreau-Jean's theta in [0.5, 1] (0.5 trapezoidal, 1 implicit Euler smooth part; "
                 "--scheme moreau-jean)")
      ->capture_default_str();
  cmd.add_option("--rtol", sim.integrator.rtol, "CVODE relative tolerance, in [2.2e-16, 1e-2]")
      ->capture_default_str();
  cmd.add_option("--atol", sim.integrator.atol, "CVODE absolute tolerance, in (0, 1e-2]")
      ->capture_default_str();
  cmd.add_option("--method", method, "CVODE method: adams | bdf")->capture_default_str();
  cmd.add_option("--max-step", sim.integrator.max_step,
                 "Largest CVODE step [s] (0 = 1/8 of the shortest natural/forcing period)")
      ->capture_default_str();
  cmd.add_option(
         "--dt-output", sim.dt_output,
         "Output grid spacing of trajectory.csv [s] (t_end / dt_output x columns x 24 bytes "
         "at most 1 GiB unless --force)")
      ->capture_default_str();
  cmd.add_option(
         "--zeno-tolerance", sim.zeno_velocity_tolerance,
         "Accumulation cut-off: impacts slower than this fraction of the velocity scale end "
         "the sequence; in (0, 1e-2]")
      ->capture_default_str();
  cmd.add_option("--max-events-per-second", sim.max_events_per_second,
                 "Stop with an error if more events fall into one simulated second")
      ->capture_default_str();
  cmd.add_flag("--force", force,
               "Run although the estimated output (above 1 GiB) or work (above 1e8 integrator "
               "steps) exceeds the limits of docs/simulation.md");
  cmd.add_flag("--quiet", quiet, "No progress or summary lines on stderr");
  cmd.add_flag("--no-figure", no_figure, "Do not run gnuplot (figure.gp is not written either)");
}

void RunOptions::check() {
  checkOutOption(out_dir);
  // The library's errors name t_end and the SimulationOptions paths; cli/field_flags.cpp names
  // the flags.
  analysis::checkRunOptions(t_end, {method, integrator, scheme}, sim);
}

void RunOptions::checkLimits(const core::LinearLagrangianSystem& system, bool has_master,
                             bool has_slave) const {
  cli::checkRunLimits(system, t_end, sim, has_master, has_slave, force);
}

void checkRunLimits(const core::LinearLagrangianSystem& system, double t_end,
                    const core::SimulationOptions& options, bool has_master, bool has_slave,
                    bool force) {
  if (force) return;
  analysis::checkRunLimits(analysis::estimateRun(system, t_end, options, has_master, has_slave),
                           options);
}

core::ProgressSink RunOptions::progress() const {
  if (quiet) return {};
  struct State {
    std::chrono::steady_clock::time_point start = std::chrono::steady_clock::now();
    std::chrono::steady_clock::time_point last = start;
  };
  auto st = std::make_shared<State>();
  const double horizon = t_end;
  return [st, horizon](double t, std::size_t events) {
    const auto now = std::chrono::steady_clock::now();
    if (now - st->last < std::chrono::seconds(2)) return;
    st->last = now;
    const double wall = std::chrono::duration<double>(now - st->start).count();
    std::cerr << "impactkit: t = " << t << " / " << horizon << " s, " << events << " events, "
              << static_cast<long>(t / wall) << " simulated s per wall s\n";
  };
}

int reportRun(const analysis::RunOutcome& outcome, const RunOptions& o) {
  if (o.quiet) return kOk;
  const auto& r = outcome.result;
  std::cerr << "impactkit: t_end = " << r.t_end << " s, " << r.log.size() << " events, "
            << r.accumulations.size() << " accumulations, " << outcome.wall_time_s << " s wall";
  if (outcome.summary.has_error) {
    std::cerr << ", V0 = " << outcome.summary.V0 << ", V_end = " << outcome.summary.V_end;
  }
  if (r.slave.inadmissible_impacts > 0) {
    std::cerr << "\nimpactkit: warning: " << r.slave.inadmissible_impacts
              << " slave impacts left inadmissible post-impact velocities (gamma_s+ < 0), the "
                 "first at t = "
              << r.slave.first_inadmissible_t
              << " (Newton's law is not compatible with switched constraints, Section 4.1)";
  }
  std::cerr << "\nimpactkit: wrote " << o.out_dir << "/{trajectory.csv,events.csv,summary.json"
            << (o.no_figure ? "" : ",figure.png,figure.svg") << "}\n";
  return kOk;
}

}  // namespace impactkit::cli
