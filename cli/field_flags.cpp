#include "field_flags.hpp"

#include <array>

namespace impactkit::cli {

namespace {

// The libraries' field paths: core::SimulationOptions paths ("integrator.rtol") and the horizon
// ("t_end"), analysis::MonteCarloOptions ("monte_carlo.<member>"), analysis::AccuracyRequest and
// accuracySweep ("accuracy.<member>"), proofs_checks::CheckSuiteOptions ("check_suite.<member>"),
// a SystemDescription's ("slave.q0"). A row with a command overrides the generic row.
constexpr std::array kRows{
    // Every command running simulations (simulate, observe, montecarlo; RunOptions).
    FieldFlag{"", "t_end", "--t-end"},
    FieldFlag{"", "example", "--example"},
    FieldFlag{"", "example.node", "--node"},
    FieldFlag{"", "example.beam_stop", "--beam-stop"},
    FieldFlag{"", "example.modes", "--modes"},
    FieldFlag{"", "example.contacts", "--contacts"},
    FieldFlag{"", "impact_law.kind", "--law"},
    FieldFlag{"", "integrator.kind", "--integrator"},
    FieldFlag{"", "integrator.method", "--method"},
    FieldFlag{"", "integrator.rtol", "--rtol"},
    FieldFlag{"", "integrator.atol", "--atol"},
    FieldFlag{"", "integrator.max_step", "--max-step"},
    FieldFlag{"", "integrator.time_stepping.scheme", "--scheme"},
    FieldFlag{"", "integrator.time_stepping.step", "--step"},
    FieldFlag{"", "integrator.time_stepping.theta", "--theta"},
    FieldFlag{"", "dt_output", "--dt-output"},
    FieldFlag{"", "zeno_velocity_tolerance", "--zeno-tolerance"},
    FieldFlag{"", "max_events_per_second", "--max-events-per-second"},
    // impact (core::evaluateImpact).
    FieldFlag{"impact", "impact.consistency_tolerance", "--consistency-tolerance"},
    FieldFlag{"impact", "impact.restitution", "--restitution"},
    FieldFlag{"impact", "impact.gamma_minus", "--gamma-minus"},
    FieldFlag{"impact", "impact.closed", "--closed"},
    // observe: the slave given by flags (core::validate of the description with that slave).
    FieldFlag{"observe", "slave.q0", "--slave-q0"},
    FieldFlag{"observe", "slave.u0", "--slave-u0"},
    FieldFlag{"observe", "slave_options.law", "--slave-law"},
    FieldFlag{"observe", "slave_options.gating.kind", "--gating"},
    FieldFlag{"observe", "slave_options.gating.ratio", "--gating-window"},
    FieldFlag{"observe", "slave_options.gating.floor", "--gating-floor"},
    FieldFlag{"observe", "slave_options.gating.memory", "--gating-memory"},
    FieldFlag{"observe", "slave_options.gating.reopen_after", "--gating-reopen"},
    FieldFlag{"observe", "slave_options.gating.move", "--gating-move"},
    FieldFlag{"observe", "slave_options.gating.fill", "--gating-fill"},
    FieldFlag{"observe", "slave_options.gating.sync_v", "--gating-sync-v"},
    FieldFlag{"observe", "measurement.latency_compensation", "--latency-compensation"},
    // montecarlo (analysis::MonteCarloOptions).
    FieldFlag{"montecarlo", "monte_carlo.trials", "--trials"},
    FieldFlag{"montecarlo", "monte_carlo.threads", "--threads"},
    FieldFlag{"montecarlo", "monte_carlo.t_end", "--t-end"},
    FieldFlag{"montecarlo", "monte_carlo.pairs", "--pairs"},
    FieldFlag{"montecarlo", "monte_carlo.sync_tolerance", "--sync-tol"},
    FieldFlag{"montecarlo", "monte_carlo.box", "--slave-box"},
    FieldFlag{"montecarlo", "monte_carlo.sigma", "--slave-gauss"},
    FieldFlag{"montecarlo", "monte_carlo.hold_contact", "--control"},
    FieldFlag{"montecarlo", "monte_carlo.vary", "--vary"},
    FieldFlag{"montecarlo", "monte_carlo.out", "--out"},
    FieldFlag{"montecarlo", "monte_carlo.resume", "--resume"},
    FieldFlag{"montecarlo", "monte_carlo.path", "--path"},
    FieldFlag{"montecarlo", "monte_carlo.center", "--center"},
    FieldFlag{"montecarlo", "monte_carlo.control", "--control"},
    // periodic and continue: the initial guess (analysis::periodicInitialGuess).
    FieldFlag{"periodic", "guess.x0", "--x0"},
    FieldFlag{"periodic", "guess.from_run", "--from-run"},
    FieldFlag{"continue", "guess.x0", "--x0"},
    // measure (analysis::MeasurementModel, corruptEventLog).
    FieldFlag{"measure", "measurement.jitter", "--jitter"},
    FieldFlag{"measure", "measurement.jitter_kind", "--jitter-kind"},
    FieldFlag{"measure", "measurement.latency", "--latency"},
    FieldFlag{"measure", "measurement.clock", "--clock"},
    FieldFlag{"measure", "measurement.p_miss", "--miss"},
    FieldFlag{"measure", "measurement.dead_time", "--dead-time"},
    FieldFlag{"measure", "measurement.false_rate", "--false-rate"},
    FieldFlag{"measure", "measurement.false_contact", "--false-contact"},
    FieldFlag{"measure", "measurement.p_swap", "--swap"},
    FieldFlag{"measure", "measurement.t_end", "--t-end"},
    FieldFlag{"measure", "measurement.events", "--events"},
    // measure without a master state to simulate: the true log is what is missing.
    FieldFlag{"measure", "master", "--events"},
    // robustness (analysis::RobustnessOptions).
    FieldFlag{"robustness", "robustness.noise", "--jitter"},
    FieldFlag{"robustness", "robustness.jitter", "--jitter"},
    FieldFlag{"robustness", "robustness.miss", "--miss"},
    FieldFlag{"robustness", "robustness.false-rate", "--false-rate"},
    FieldFlag{"robustness", "robustness.latency", "--latency"},
    FieldFlag{"robustness", "robustness.dead-time", "--dead-time"},
    FieldFlag{"robustness", "robustness.swap", "--swap"},
    FieldFlag{"robustness", "robustness.clock", "--clock"},
    FieldFlag{"robustness", "robustness.latency-known", "--latency-known"},
    FieldFlag{"robustness", "robustness.gating", "--gating"},
    FieldFlag{"robustness", "slave_options.gating.kind", "--gating"},
    FieldFlag{"robustness", "slave_options.gating.ratio", "--gating-window"},
    FieldFlag{"robustness", "slave_options.gating.floor", "--gating-floor"},
    FieldFlag{"robustness", "slave_options.gating.memory", "--gating-memory"},
    FieldFlag{"robustness", "slave_options.gating.reopen_after", "--gating-reopen"},
    FieldFlag{"robustness", "slave_options.gating.move", "--gating-move"},
    FieldFlag{"robustness", "slave_options.gating.fill", "--gating-fill"},
    FieldFlag{"robustness", "slave_options.gating.sync_v", "--gating-sync-v"},
    FieldFlag{"robustness", "robustness.trials", "--trials"},
    FieldFlag{"robustness", "robustness.t_end", "--t-end"},
    FieldFlag{"robustness", "robustness.threads", "--threads"},
    FieldFlag{"robustness", "robustness.box", "--slave-box"},
    FieldFlag{"robustness", "robustness.tail_fraction", "--tail"},
    FieldFlag{"robustness", "robustness.v_sync", "--v-sync"},
    FieldFlag{"robustness", "robustness.system", "--system"},
    FieldFlag{"robustness", "robustness.out", "--out"},
    FieldFlag{"robustness", "monte_carlo.resume", "--resume"},
    // accuracy (analysis::AccuracyRequest, accuracySweep; the sweep's configurations are
    // SimulationOptions built from --rtols, --atol-factor and --steps, compared on the
    // --horizon-dt grid).
    FieldFlag{"accuracy", "accuracy.t_end", "--t-end"},
    FieldFlag{"accuracy", "accuracy.events", "--compare-events"},
    FieldFlag{"accuracy", "accuracy.times", "--times"},
    FieldFlag{"accuracy", "accuracy.horizon_dt", "--horizon-dt"},
    FieldFlag{"accuracy", "accuracy.horizon_threshold", "--threshold"},
    FieldFlag{"accuracy", "accuracy.repeats", "--repeats"},
    FieldFlag{"accuracy", "accuracy.rtols", "--rtols"},
    FieldFlag{"accuracy", "accuracy.steps", "--steps"},
    FieldFlag{"accuracy", "accuracy.atol_factor", "--atol-factor"},
    FieldFlag{"accuracy", "integrator.rtol", "--rtols"},
    FieldFlag{"accuracy", "integrator.atol", "--atol-factor"},
    FieldFlag{"accuracy", "integrator.time_stepping.step", "--steps"},
    FieldFlag{"accuracy", "dt_output", "--horizon-dt"},
    // lyapunov (analysis::LyapunovOptions, LyapunovStudyOptions, ObserverExponentOptions, and the
    // tangent's own check of its master run, core::validateTangentOptions).
    FieldFlag{"lyapunov", "lyapunov.transient", "--transient"},
    FieldFlag{"lyapunov", "lyapunov.exponents", "--exponents"},
    FieldFlag{"lyapunov", "lyapunov.renormalise", "--renormalise"},
    FieldFlag{"lyapunov", "lyapunov.windows", "--windows"},
    FieldFlag{"lyapunov", "lyapunov.finite_time_intervals", "--ft-intervals"},
    FieldFlag{"lyapunov", "lyapunov.histogram_bins", "--bins"},
    FieldFlag{"lyapunov", "lyapunov.capture_rank_tolerance", "--capture-tol"},
    FieldFlag{"lyapunov", "lyapunov.checkpoint_every", "--checkpoint-every"},
    FieldFlag{"lyapunov", "lyapunov.resume", "--resume"},
    FieldFlag{"lyapunov", "lyapunov.montecarlo", "--montecarlo"},
    FieldFlag{"lyapunov", "observer_exponent.transient", "--transient"},
    FieldFlag{"lyapunov", "observer_exponent.interval", "--observer-interval"},
    FieldFlag{"lyapunov", "observer_exponent.size", "--observer-size"},
    FieldFlag{"lyapunov", "observer_exponent.windows", "--windows"},
    FieldFlag{"lyapunov", "observer_exponent.resume", "--resume"},
    FieldFlag{"lyapunov", "tangent.simulation.integrator.kind", "--integrator"},
    FieldFlag{"lyapunov", "tangent.simulation.integrator.rtol", "--rtol"},
    FieldFlag{"lyapunov", "tangent.simulation.integrator.atol", "--atol"},
    FieldFlag{"lyapunov", "tangent.simulation.integrator.max_step", "--max-step"},
    FieldFlag{"lyapunov", "tangent.simulation.zeno_velocity_tolerance", "--zeno-tolerance"},
    FieldFlag{"lyapunov", "tangent.simulation.max_events_per_second", "--max-events-per-second"},
    // certify (proofs_checks::runCertifyStudy's CertifyRequest).
    FieldFlag{"certify", "certification.domain", "--domain"},
    FieldFlag{"certify", "certification.restitution", "--restitution"},
    FieldFlag{"certify", "certification.closed", "--closed"},
    FieldFlag{"certify", "certification.all_subsets", "--all-subsets"},
    FieldFlag{"certify", "certification.samples", "--samples"},
    FieldFlag{"certify", "certification.sweep", "--sweep"},
    FieldFlag{"certify", "certification.sweep_resolution", "--sweep-resolution"},
    FieldFlag{"certify", "certification.margin_starts", "--margin-starts"},
    FieldFlag{"certify", "certification.monotonicity_tolerance", "--monotonicity-tolerance"},
    FieldFlag{"certify", "certification.full_dimension_tolerance", "--full-dimension-tolerance"},
    // check (proofs_checks::CheckSuiteOptions).
    FieldFlag{"check", "check_suite.only", "--only"},
    FieldFlag{"check", "check_suite.t_end", "--t-end"},
    FieldFlag{"check", "check_suite.samples", "--samples"},
    // periodic (analysis::PeriodicOrbitOptions, PoincareMapOptions; the tangent's grazing
    // tolerance is set from --grazing-velocity-tol).
    FieldFlag{"periodic", "poincare.period_multiple", "--period-multiple"},
    FieldFlag{"periodic", "periodic.tolerance", "--tolerance"},
    FieldFlag{"periodic", "periodic.max_iterations", "--max-iterations"},
    FieldFlag{"periodic", "periodic.grazing_gap_tolerance", "--grazing-gap-tol"},
    FieldFlag{"periodic", "periodic.grazing_velocity_tolerance", "--grazing-velocity-tol"},
    FieldFlag{"periodic", "tangent.grazing_tolerance", "--grazing-velocity-tol"},
    FieldFlag{"periodic", "periodic.samples_per_period", "--samples"},
    FieldFlag{"periodic", "periodic.transient", "--transient-periods"},
    FieldFlag{"periodic", "periodic.x0", "--x0"},
    // continue (analysis::ContinuationOptions with its PeriodicOrbitOptions, the parameter).
    FieldFlag{"continue", "continuation.parameter", "--parameter"},
    FieldFlag{"continue", "continuation.from", "--from"},
    FieldFlag{"continue", "continuation.to", "--to"},
    FieldFlag{"continue", "continuation.x0", "--x0"},
    FieldFlag{"continue", "continuation.initial_step", "--step"},
    FieldFlag{"continue", "continuation.min_step", "--min-step"},
    FieldFlag{"continue", "continuation.max_step", "--max-step"},
    FieldFlag{"continue", "continuation.min_step, continuation.initial_step, continuation.max_step",
              "--min-step, --step, --max-step"},
    FieldFlag{"continue", "continuation.max_points", "--max-points"},
    FieldFlag{"continue", "continuation.corrector_tolerance", "--corrector-tol"},
    FieldFlag{"continue", "continuation.location_tolerance", "--location-tol"},
    FieldFlag{"continue", "continuation.parameter_step", "--parameter-step"},
    FieldFlag{"continue", "continuation.switch_eps", "--switch-eps"},
    FieldFlag{"continue", "continuation.max_period_multiple", "--max-period-multiple"},
    FieldFlag{"continue", "continuation.max_branches", "--max-branches"},
    FieldFlag{"continue", "continuation.grazing_measure_stop", "--grazing-stop"},
    FieldFlag{"continue", "poincare.period_multiple", "--period-multiple"},
    FieldFlag{"continue", "periodic.grazing_gap_tolerance", "--grazing-gap-tol"},
    FieldFlag{"continue", "periodic.grazing_velocity_tolerance", "--grazing-velocity-tol"},
    FieldFlag{"continue", "tangent.grazing_tolerance", "--grazing-velocity-tol"},
    FieldFlag{"continue", "periodic.samples_per_period", "--samples"},
    FieldFlag{"continue", "periodic.transient", "--transient-periods"},
    FieldFlag{"continue", "periodic.x0", "--x0"},
    // bifurcation (analysis::BifurcationOptions; the parameter's name and values are checked by
    // analysis/system_parameter.hpp at continuation.parameter).
    FieldFlag{"bifurcation", "continuation.parameter", "--parameter"},
    FieldFlag{"bifurcation", "bifurcation.from", "--from"},
    FieldFlag{"bifurcation", "bifurcation.to", "--to"},
    FieldFlag{"bifurcation", "bifurcation.values", "--values"},
    FieldFlag{"bifurcation", "bifurcation.transient_periods", "--transient-periods"},
    FieldFlag{"bifurcation", "bifurcation.sample_periods", "--sample-periods"},
    FieldFlag{"bifurcation", "bifurcation.section", "--section"},
    FieldFlag{"bifurcation", "impact_map.contact", "--section"},
    FieldFlag{"bifurcation", "bifurcation.direction", "--direction"},
    FieldFlag{"bifurcation", "bifurcation.blocks", "--blocks"},
    FieldFlag{"bifurcation", "bifurcation.threads", "--threads"},
    FieldFlag{"bifurcation", "bifurcation.distinct_tolerance", "--distinct-tol"},
    FieldFlag{"bifurcation", "bifurcation.coordinate", "--coordinate"},
    FieldFlag{"bifurcation", "bifurcation.overlay", "--overlay"},
    FieldFlag{"bifurcation", "bifurcation.out", "--out"},
    FieldFlag{"bifurcation", "bifurcation.system", "--system"},
    FieldFlag{"bifurcation", "monte_carlo.resume", "--resume"},
    // basins (analysis::BasinOptions).
    FieldFlag{"basins", "basins.x_coordinate", "--x-coordinate"},
    FieldFlag{"basins", "basins.y_coordinate", "--y-coordinate"},
    FieldFlag{"basins", "basins.x_range", "--x-range"},
    FieldFlag{"basins", "basins.y_range", "--y-range"},
    FieldFlag{"basins", "basins.resolution", "--resolution"},
    FieldFlag{"basins", "basins.transient_periods", "--transient-periods"},
    FieldFlag{"basins", "basins.max_period", "--max-period"},
    FieldFlag{"basins", "basins.tolerance", "--tolerance"},
    FieldFlag{"basins", "basins.orbits", "--orbits"},
    FieldFlag{"basins", "basins.threads", "--threads"},
    FieldFlag{"basins", "basins.out", "--out"},
    FieldFlag{"basins", "basins.system", "--system"},
    FieldFlag{"basins", "continuation.parameter", "--parameter"},
    FieldFlag{"basins", "basins.value", "--value"},
    FieldFlag{"basins", "monte_carlo.resume", "--resume"},
};

std::string_view lookup(std::string_view command, std::string_view field) {
  std::string_view generic;
  for (const auto& row : kRows) {
    if (row.field != field) continue;
    if (row.command == command) return row.flag;
    if (row.command.empty()) generic = row.flag;
  }
  return generic;
}

}  // namespace

std::span<const FieldFlag> fieldFlags() {
  return kRows;
}

std::string flagForField(std::string_view command, std::string_view field) {
  std::string out;
  bool mapped = false;
  for (std::size_t start = 0; start <= field.size();) {
    const std::size_t comma = field.find(", ", start);
    const std::string_view part = field.substr(
        start, comma == std::string_view::npos ? std::string_view::npos : comma - start);
    const std::string_view flag = lookup(command, part);
    mapped = mapped || !flag.empty();
    if (!out.empty()) out += ", ";
    out += flag.empty() ? part : flag;
    if (comma == std::string_view::npos) break;
    start = comma + 2;
  }
  return mapped ? out : std::string();
}

}  // namespace impactkit::cli
