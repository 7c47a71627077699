#pragma once
/// \file
/// \brief The work-precision study of the integrators (issue 5, section 3): every configuration
/// (CVODE at a tolerance, the time stepper at a step, ...) against a reference run (by default
/// the exact piecewise-LTI flow, IntegratorKind::Exact): the error of the first N master event
/// times, of the master state at chosen times and of the observer's V(t) there, the wall time,
/// CVODE's counters, and the time at which each run parts from the reference (the horizon of
/// meaningful comparison of a chaotic master). docs/simulation.md, "Accuracy study".

#include <filesystem>
#include <functional>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "impactkit/core/integrators/cvode_integrator.hpp"
#include "impactkit/core/integrators/integrator_options.hpp"
#include "impactkit/core/model/linear_lagrangian_system.hpp"
#include "impactkit/core/model/system_description.hpp"
#include "impactkit/laws/errors.hpp"

namespace impactkit::analysis {

struct AccuracyRow;

/// One integrator configuration of the study.
struct AccuracyConfiguration {
  std::string label;   ///< e.g. "cvode rtol=1e-08" (a row of the table)
  std::string family;  ///< a series of the plot, e.g. "cvode", "timestep v-preserving"
  core::SimulationOptions options;
};

/// The configurations the CLI sweeps by default: CVODE at each rtol with atol = rtol * 1e-2
/// (atol_factor), and the time stepper at each step for both schemes. Throws laws::InputError
/// (field "accuracy.rtols", "accuracy.steps", "accuracy.atol_factor") for a value that is not a
/// finite number > 0, or when both lists are empty.
[[nodiscard]] std::vector<AccuracyConfiguration> accuracySweep(const std::vector<double>& rtols,
                                                               const std::vector<double>& steps,
                                                               const core::SimulationOptions& base,
                                                               double atol_factor = 1e-2);

struct AccuracyRequest {
  core::InitialState master;
  /// With a slave, every configuration also runs the observer (master + slave) and V(t) of
  /// eq. 47 at `times` is compared with the reference's.
  std::optional<core::InitialState> slave;
  double t_end = 0.0;
  std::vector<AccuracyConfiguration> configurations;
  AccuracyConfiguration reference{"exact (reference)", "exact", [] {
                                    core::SimulationOptions o;
                                    o.integrator.kind = core::IntegratorKind::Exact;
                                    return o;
                                  }()};
  /// How many of the reference's first master events are compared (> 0).
  int events = 25;
  /// Times (in (0, t_end]) at which the master state and V are compared, sampled as
  /// SampleKind::Grid through SimulationOptions::extra_output_times.
  std::vector<double> times;
  /// Spacing of the grid on which each run's state is compared with the reference's to find
  /// where they part (overrides every configuration's dt_output).
  double horizon_dt = 0.01;
  /// A run has parted from the reference at the first grid time where
  /// |x - x_ref|_inf > horizon_threshold * (state scale = max_t |x_ref(t)|_inf), x = (q_m, u_m).
  double horizon_threshold = 1e-3;
  /// The time at which the horizon configuration (the tightest CVODE run) is checked to agree
  /// with the reference, and the agreement expected there (relative to the state scale): the
  /// issue's "integrators that agree to 1e-6 at t = 10".
  double agreement_time = 10.0;
  double agreement_tolerance = 1e-6;
  /// Two samples (or events) are the same instant when their times differ by at most this.
  double time_match_tolerance = 1e-9;
  /// Each master run is repeated this often and the smallest wall time kept (>= 1).
  int repeats = 1;
  /// Called after each configuration (and the reference) with its finished row.
  std::function<void(const AccuracyRow&)> on_row;
};

/// What one configuration achieved against the reference.
struct AccuracyRow {
  std::string label, family;
  core::SimulationOptions options;
  /// "ok" or "error: <message>" (the run threw; the numbers below are then NaN/0).
  std::string status = "ok";
  bool is_reference = false;
  double wall_time_s = std::numeric_limits<double>::quiet_NaN();           ///< master run
  double observer_wall_time_s = std::numeric_limits<double>::quiet_NaN();  ///< master + slave
  /// Events: the reference's first N events matched with this run's (docs/simulation.md).
  int events_compared = 0;  ///< reference events with a counterpart here
  int events_missing = 0;   ///< reference events (of the first N) without one
  int events_extra = 0;     ///< events here before the N-th reference event and unmatched
  double event_time_error = std::numeric_limits<double>::quiet_NaN();  ///< max |t_k - t_k,ref|
  std::vector<double> event_errors;  ///< t_k - t_k,ref per reference event (NaN if missing)
  /// Max-norm error of (q_m, u_m) at each requested time (NaN where a time was not sampled),
  /// and the largest of them.
  std::vector<double> state_errors;
  double state_error = std::numeric_limits<double>::quiet_NaN();
  /// |V(t) - V_ref(t)| / V_ref(0) at each requested time, and the largest (NaN without slave).
  std::vector<double> V_errors;
  double V_error = std::numeric_limits<double>::quiet_NaN();
  /// |x - x_ref|_inf / scale on the horizon grid at agreement_time, and the first grid time
  /// where it exceeds horizon_threshold (NaN: never within t_end).
  double agreement = std::numeric_limits<double>::quiet_NaN();
  double parts_at = std::numeric_limits<double>::quiet_NaN();
  core::IntegratorStatistics cvode;
  std::size_t master_events = 0;  ///< events of the whole master run
};

struct AccuracyResult {
  AccuracyRow reference;
  std::vector<AccuracyRow> rows;  ///< in the order of the configurations
  double state_scale = 0.0;       ///< max_t |x_ref(t)|_inf on the horizon grid
  double V0 = std::numeric_limits<double>::quiet_NaN();  ///< V_ref(0) (with a slave)
  std::vector<double> times;                             ///< the comparison times used
  /// The horizon: parts_at of the tightest successful CVODE configuration (if none, of the
  /// configuration closest to the reference at agreement_time); NaN if it never parts.
  std::string horizon_label;
  double horizon = std::numeric_limits<double>::quiet_NaN();
  double horizon_agreement = std::numeric_limits<double>::quiet_NaN();
  bool horizon_agrees_at_agreement_time = false;
  double agreement_time_used = 0.0;  ///< min(agreement_time, t_end)
};

/// Checks a request: laws::InputError with the field ("accuracy.t_end", "accuracy.events",
/// "accuracy.times", "accuracy.horizon_dt", "accuracy.horizon_threshold" in (0, 1],
/// "accuracy.repeats", ...). runAccuracyStudy calls it first; a front end may call it before it
/// prepares the output directory. The configurations' own options are not checked here (a
/// configuration that fails is a row status).
void validateAccuracyRequest(const AccuracyRequest& rq);

/// Runs the study. Throws laws::InputError naming the field for a bad request, and what the
/// reference run throws (without a reference there is no study); a configuration that throws
/// gets status "error: <message>" and the study goes on.
[[nodiscard]] AccuracyResult runAccuracyStudy(const core::LinearLagrangianSystem& system,
                                              const AccuracyRequest& request);

/// Every file writeAccuracyStudy may write in its directory (for prepareOutputDirectory).
[[nodiscard]] std::vector<std::string> accuracyStudyFiles();

/// Writes dir/accuracy.csv (one row per configuration, the reference first), dir/accuracy.md
/// (table, horizon, command line), dir/summary.json ({"results", "run"}) atomically, and the
/// work-precision plot dir/accuracy.png/svg (gnuplot; not with figure = false).
void writeAccuracyStudy(const std::filesystem::path& dir,
                        const core::LinearLagrangianSystem& system, const AccuracyRequest& request,
                        const AccuracyResult& result, const std::string& system_label,
                        const std::string& command_line, double wall_time_s, bool figure = true);

/// The CSV text of accuracy.csv (header + one line per row).
[[nodiscard]] std::string accuracyCsv(const AccuracyResult& result);

}  // namespace impactkit::analysis
