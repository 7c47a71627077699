#include "impactkit/analysis/study_setup.hpp"

#include <fmt/format.h>

#include <charconv>
#include <cmath>
#include <sstream>

#include "impactkit/analysis/periodic_orbit.hpp"
#include "impactkit/analysis/run_estimate.hpp"
#include "impactkit/analysis/system_parameter.hpp"
#include "impactkit/laws/errors.hpp"

namespace impactkit::analysis {

namespace {

/// "a,b" as two finite numbers, or nothing.
std::optional<std::pair<double, double>> parsePair(const std::string& text) {
  const auto comma = text.find(',');
  if (comma == std::string::npos) return std::nullopt;
  auto number = [](const std::string& item) -> std::optional<double> {
    double v = 0.0;
    const char* first = item.data();
    const char* last = item.data() + item.size();
    if (first < last && *first == '+') ++first;
    const auto [ptr, ec] = std::from_chars(first, last, v);
    if (item.empty() || ec != std::errc() || ptr != last || !std::isfinite(v)) return std::nullopt;
    return v;
  };
  const auto a = number(text.substr(0, comma));
  const auto b = number(text.substr(comma + 1));
  if (!a || !b) return std::nullopt;
  return std::make_pair(*a, *b);
}

}  // namespace

void applyMonteCarloSetup(const MonteCarloSetup& setup, const core::SystemDescription& system,
                          MonteCarloOptions& options) {
  // The path (docs/montecarlo.md, "Two paths"): auto = the ensemble unless the integrator given
  // is cvode or timestep, which then runs per trial (the independent cross-check). The
  // ensemble's master runs with the integrator if given, else exact.
  const bool exact = options.simulation.integrator.kind == core::IntegratorKind::Exact;
  if (setup.path == "auto") {
    options.path =
        !setup.integrator_given || exact ? MonteCarloPath::Ensemble : MonteCarloPath::PerTrial;
  } else if (setup.path == "ensemble") {
    options.path = MonteCarloPath::Ensemble;
  } else if (setup.path == "per-trial") {
    options.path = MonteCarloPath::PerTrial;
  } else {
    throw laws::InputError("monte_carlo.path",
                           "'" + setup.path + "' (expected auto, ensemble or per-trial)");
  }
  if (options.path == MonteCarloPath::Ensemble && !setup.integrator_given)
    options.simulation.integrator.kind = core::IntegratorKind::Exact;
  if (!setup.box.empty() && !setup.sigma.empty())
    throw laws::InputError("monte_carlo.box, monte_carlo.sigma", "exclude each other");
  options.box = setup.box;
  options.sigma = setup.sigma;
  // Default: a box of +-1 around the center on every component.
  if (options.box.empty() && options.sigma.empty())
    options.box.assign(2 * static_cast<std::size_t>(system.dofs()), {-1.0, 1.0});
  if (setup.center != "slave" && setup.center != "master")
    throw laws::InputError("monte_carlo.center",
                           "'" + setup.center + "' (expected slave or master)");
  options.center_on_master = setup.center == "master";
  options.vary.clear();
  for (const auto& v : setup.vary) options.vary.push_back(parseParameterRange(v, system.dofs()));
  const std::string& c = setup.control;
  if (c == "none") {
    options.control = NegativeControl::None;
  } else if (c == "newton-slave") {
    options.control = NegativeControl::NewtonSlave;
  } else if (c.rfind("hold-closed:", 0) == 0) {
    options.control = NegativeControl::HoldClosed;
    const auto v = parsePair(c.substr(12));
    if (!v || v->first < 0 || v->first != std::floor(v->first) || v->first > 1e9)
      throw laws::InputError("monte_carlo.control",
                             "expected hold-closed:CONTACT,T (e.g. hold-closed:0,50)");
    options.hold_contact = static_cast<int>(v->first);
    options.hold_from = v->second;
  } else {
    throw laws::InputError("monte_carlo.control",
                           "'" + c + "' (expected none, newton-slave or hold-closed:CONTACT,T)");
  }
}

void checkMonteCarloLimits(const core::LinearLagrangianSystem& system,
                           const MonteCarloOptions& options, bool force) {
  if (force) return;
  // Every trial is one observer run over t_end (the master's runs are shared).
  const RunEstimate trial = estimateRun(system, options.t_end, options.simulation, true, true);
  checkRunLimits(trial, options.simulation);
  // The study as a whole: trials x the work of a trial, and trials.jsonl.
  if (options.trials >= 1) checkStudyLimits(trial, options.trials, system.dofs());
}

PeriodicGuess periodicInitialGuess(const StroboscopicMap& map,
                                   const core::SystemDescription& system,
                                   const PeriodicGuessSetup& setup) {
  if (setup.x0 && setup.from_run >= 0.0)
    throw laws::InputError("guess.x0, guess.from_run", "give one initial guess, not both");
  if (setup.from_run >= 0.0 && !std::isfinite(setup.from_run))
    throw laws::InputError("guess.from_run", "must be a finite number >= 0");
  PeriodicGuess guess;
  if (setup.x0) {
    if (setup.x0->size() != map.dimension())
      throw laws::InputError("guess.x0", fmt::format("{} values given, the state (q, u) has {}",
                                                     setup.x0->size(), map.dimension()));
    guess.x = *setup.x0;
    guess.source = "--x0";
    return guess;
  }
  if (!system.master)
    throw laws::InputError("master",
                           "the system has no master initial state (master.q0, master.u0); give "
                           "an initial guess x0");
  Eigen::VectorXd x(map.dimension());
  x << system.master->q0, system.master->u0;
  const int periods = setup.from_run >= 0.0
                          ? static_cast<int>(std::floor(setup.from_run / map.forcingPeriod()))
                          : setup.transient_periods;
  guess.x = stroboscopicTransient(map, x, periods);
  guess.source = fmt::format("the master's initial state after {} forcing periods ({} s)", periods,
                             periods * map.forcingPeriod());
  return guess;
}

void prepareLyapunovStudy(const core::LinearLagrangianSystem& system, LyapunovStudyOptions& options,
                          bool force) {
  options.tangent.keep_saltation_matrices = false;
  options.observer_options.simulation = options.tangent.simulation;
  if (!system.description().master)
    throw laws::InputError("master",
                           "the system has no master initial state (master.q0, master.u0): the "
                           "spectrum is that of the master's trajectory");
  // One master run with the tangent over t_end (and, with the observer, a master and the slave
  // segments over it again).
  if (!force)
    checkRunLimits(estimateRun(system, options.spectrum.t_end, options.tangent.simulation, true,
                               options.observer),
                   options.tangent.simulation);
}

void applyBifurcationSetup(const BifurcationSetup& setup, BifurcationOptions& options) {
  options.section = parseSection(setup.section);
  const std::string& d = setup.direction;
  if (d != "up" && d != "down" && d != "both")
    throw laws::InputError("bifurcation.direction", "'" + d + "' (expected up, down or both)");
  options.up = d != "down";
  options.down = d != "up";
  options.simulation.integrator.kind =
      core::integratorKindFromString(setup.integrator, "integrator.kind");
  if (options.simulation.integrator.kind == core::IntegratorKind::TimeStep)
    throw laws::InputError("integrator.kind",
                           "timestep is not offered (the impact section needs located impacts): "
                           "exact or cvode");
}

core::SystemDescription basinSystem(const BasinSetup& setup,
                                    const core::SystemDescription& system) {
  if (setup.parameter.has_value() != setup.value.has_value())
    throw laws::InputError("continuation.parameter, basins.value", "give both or neither");
  if (!setup.parameter) return system;
  return withSystemParameter(parseSystemParameter(*setup.parameter), system, *setup.value);
}

void readBasinOrbits(const BasinSetup& setup, const core::SystemDescription& system,
                     BasinOptions& options) {
  // A periodic's summary.json: its orbit; a continue's: its stable orbits at this system's value.
  for (const auto& f : setup.orbits)
    for (auto& orbit : readKnownOrbits(f, system)) options.orbits.push_back(std::move(orbit));
}

void applyRobustnessSetup(const RobustnessSetup& setup, const core::SystemDescription& system,
                          RobustnessOptions& options) {
  options.gating.clear();
  for (const auto& item : setup.gating) {
    std::stringstream ss(item);
    for (std::string g; std::getline(ss, g, ',');) {
      if (g != "none" && g != "window")
        throw laws::InputError("robustness.gating",
                               "'" + g + "' (expected none, window or none,window)");
      options.gating.push_back(core::gatingKindFromString(g));
    }
  }
  if (!setup.integrator_given) options.simulation.integrator.kind = core::IntegratorKind::Exact;
  if (options.box.empty())
    options.box.assign(2 * static_cast<std::size_t>(system.dofs()), {-1.0, 1.0});
}

void checkRobustnessLimits(const core::LinearLagrangianSystem& system,
                           const RobustnessOptions& options, bool force) {
  // One master and (sub-studies x trials) slave runs over t_end.
  if (!force)
    checkRunLimits(estimateRun(system, options.t_end, options.simulation, true, true),
                   options.simulation);
}

}  // namespace impactkit::analysis
