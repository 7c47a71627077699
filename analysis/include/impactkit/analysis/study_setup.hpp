#pragma once
/// \file
/// \brief The assembly and validation of a study from its front end's choices (the CLI's flags,
/// the Python module's keywords; docs/python.md): one function per study, so that both front
/// ends check the same things in the same order and name the same field paths
/// (laws::InputError "monte_carlo.path", "monte_carlo.box", ...; cli/field_flags.cpp names their
/// flags). The Monte-Carlo study is Theorem 1 sampled over slave initial states (eq. 47's V), as
/// robustness is under noisy collision times; bifurcation and basins sample P(x).

#include <Eigen/Core>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "impactkit/analysis/basins.hpp"
#include "impactkit/analysis/bifurcation_diagram.hpp"
#include "impactkit/analysis/lyapunov_study.hpp"
#include "impactkit/analysis/monte_carlo.hpp"
#include "impactkit/analysis/poincare_map.hpp"
#include "impactkit/analysis/robustness_study.hpp"
#include "impactkit/core/model/linear_lagrangian_system.hpp"

namespace impactkit::analysis {

/// What a front end chooses for a Monte-Carlo study beyond MonteCarloOptions' plain numbers
/// (the defaults are the CLI's).
struct MonteCarloSetup {
  /// "auto" (the ensemble unless the integrator was chosen and is not exact: then per trial),
  /// "ensemble" or "per-trial" (field monte_carlo.path).
  std::string path = "auto";
  /// Whether the user chose options.simulation.integrator.kind (else the ensemble runs exact).
  bool integrator_given = false;
  /// Uniform offsets (lo, hi) per component of (q0, u0); with `sigma` empty and this empty: a box
  /// of +-1 on each of the 2f components.
  std::vector<std::pair<double, double>> box;
  /// Gaussian offsets' standard deviations (2f values); excludes `box`.
  std::vector<double> sigma;
  std::string center = "slave";   ///< "slave" | "master" (field monte_carlo.center)
  std::vector<std::string> vary;  ///< "KEY=lo:hi" each (parseParameterRange)
  /// "none" | "newton-slave" | "hold-closed:CONTACT,T" (field monte_carlo.control).
  std::string control = "none";
};

/// Fills options.path, .simulation.integrator.kind (exact for an ensemble the user did not
/// give an integrator for), .box / .sigma, .center_on_master, .vary, .control, .hold_contact,
/// .hold_from from `setup`, refusing (laws::InputError) an unknown path, center or control, box
/// with sigma, and a malformed hold-closed. The study's own checks stay in runMonteCarlo.
void applyMonteCarloSetup(const MonteCarloSetup& setup, const core::SystemDescription& system,
                          MonteCarloOptions& options);

/// The study's run limits (unless `force`): one trial's run (checkRunLimits on estimateRun with
/// a master and a slave over options.t_end) and the study as a whole (checkStudyLimits: trials x
/// the work of a trial, trials.jsonl's size). analysis::RunTooLarge names the fields.
void checkMonteCarloLimits(const core::LinearLagrangianSystem& system,
                           const MonteCarloOptions& options, bool force);

/// The initial guess of Newton shooting (periodic, continue) as a front end chooses it.
struct PeriodicGuessSetup {
  std::optional<Eigen::VectorXd> x0;  ///< q_1..q_f, u_1..u_f at t = 0 (mod T) (field guess.x0)
  /// >= 0: the master's state after this long a run [s], rounded down to whole forcing periods
  /// (field guess.from_run); < 0: after transient_periods forcing periods.
  double from_run = -1.0;
  int transient_periods = 100;
};

/// The guess and how it was obtained ("--x0" when given, else the transient's description).
struct PeriodicGuess {
  Eigen::VectorXd x;
  std::string source;
};

/// Checks `setup` (laws::InputError: x0 with from_run, a non-finite from_run, x0 of the wrong
/// size, fields "guess.*"; no x0 and no master state: field "master") and, without x0, runs the
/// master from its initial state for the transient (stroboscopicTransient). `stop` (may be
/// null) is not polled inside the transient, which is at most from_run seconds long.
[[nodiscard]] PeriodicGuess periodicInitialGuess(const StroboscopicMap& map,
                                                 const core::SystemDescription& system,
                                                 const PeriodicGuessSetup& setup);

/// Completes a Lyapunov study's options from what a front end gave (spectrum, tangent.simulation,
/// observer, the observer's interval and size): the observer runs with the tangent's simulation
/// options, the saltation matrices are not kept; then checks that the system has a master
/// initial state (field "master") and, unless `force`, the run limits of one master run with the
/// tangent over spectrum.t_end (with the observer: and the slave's segments). The study's own
/// checks stay in runLyapunovStudy.
void prepareLyapunovStudy(const core::LinearLagrangianSystem& system, LyapunovStudyOptions& options,
                          bool force);

/// A bifurcation diagram's choices beyond BifurcationOptions' numbers (the CLI's defaults).
struct BifurcationSetup {
  std::string section = "strobe", direction = "up", integrator = "exact";
};

/// Fills options.section (parseSection), .up and .down ("up" | "down" | "both", field
/// bifurcation.direction), .simulation.integrator.kind ("exact" | "cvode": the impact section
/// needs located impacts; field integrator.kind), in this order (laws::InputError).
void applyBifurcationSetup(const BifurcationSetup& setup, BifurcationOptions& options);

/// A basins grid's choices beyond BasinOptions' numbers.
struct BasinSetup {
  std::optional<std::string> parameter;  ///< a system parameter (parseSystemParameter) ...
  std::optional<double> value;           ///< ... set to this value first (both or neither)
  std::vector<std::string> orbits;       ///< summary.json files classified by (readKnownOrbits)
};

/// `system` with setup.parameter at setup.value (withSystemParameter; not validated: the front
/// end validates it); laws::InputError "continuation.parameter, basins.value" unless both or
/// neither are given.
[[nodiscard]] core::SystemDescription basinSystem(const BasinSetup& setup,
                                                  const core::SystemDescription& system);

/// Appends to options.orbits those of setup.orbits' files, read on the validated basinSystem.
void readBasinOrbits(const BasinSetup& setup, const core::SystemDescription& system,
                     BasinOptions& options);

/// A robustness study's choices beyond RobustnessOptions' numbers.
struct RobustnessSetup {
  /// The gates, each a sub-study: "none" | "window", several per item separated by commas.
  std::vector<std::string> gating = {"none,window"};
  bool integrator_given = false;  ///< else the study runs exact (both examples are linear)
};

/// Fills options.gating (laws::InputError at "robustness.gating" for an unknown gate),
/// .simulation.integrator.kind and, when options.box is empty, a box of +-1 on each of the 2f
/// components of (q0, u0).
void applyRobustnessSetup(const RobustnessSetup& setup, const core::SystemDescription& system,
                          RobustnessOptions& options);

/// Unless `force`, the run limits of a master and its slave over options.t_end (RunTooLarge).
void checkRobustnessLimits(const core::LinearLagrangianSystem& system,
                           const RobustnessOptions& options, bool force);

}  // namespace impactkit::analysis
