#define BOOST_TEST_MODULE cli.field_flags
#include <boost/test/unit_test.hpp>

#include <CLI/CLI.hpp>
#include <cmath>
#include <filesystem>
#include <map>
#include <new>
#include <stdexcept>
#include <string>
#include <system_error>
#include <utility>
#include <vector>

#include "cli_support.hpp"
#include "commands.hpp"
#include "error_report.hpp"
#include "field_flags.hpp"
#include "impactkit/analysis/accuracy_study.hpp"
#include "impactkit/analysis/basins.hpp"
#include "impactkit/analysis/bifurcation_diagram.hpp"
#include "impactkit/analysis/continuation.hpp"
#include "impactkit/analysis/continuation_study.hpp"
#include "impactkit/analysis/gnuplot.hpp"
#include "impactkit/analysis/lyapunov_study.hpp"
#include "impactkit/analysis/measurement_model.hpp"
#include "impactkit/analysis/measurement_run.hpp"
#include "impactkit/analysis/monte_carlo.hpp"
#include "impactkit/analysis/periodic_orbit.hpp"
#include "impactkit/analysis/robustness_study.hpp"
#include "impactkit/analysis/run_directory.hpp"
#include "impactkit/analysis/run_estimate.hpp"
#include "impactkit/analysis/run_setup.hpp"
#include "impactkit/analysis/study_setup.hpp"
#include "impactkit/analysis/system_parameter.hpp"
#include "impactkit/core/examples/examples.hpp"
#include "impactkit/core/integrators/integrator_options.hpp"
#include "impactkit/core/io/io_error.hpp"
#include "impactkit/core/model/single_impact.hpp"
#include "impactkit/core/model/validation.hpp"
#include "impactkit/laws/errors.hpp"
#include "impactkit/laws/lcp.hpp"
#include "impactkit/proofs_checks/certification_problem.hpp"
#include "impactkit/proofs_checks/check_suite.hpp"

// The error convention (docs/architecture.md, "Errors"): the libraries throw laws::InputError
// with a field path or laws::NumericalError; the CLI names each path by its flag
// (cli/field_flags.cpp) and turns the types into exit codes in one place (cli/error_report.cpp).

namespace cli = impactkit::cli;
namespace core = impactkit::core;
namespace analysis = impactkit::analysis;
namespace laws = impactkit::laws;
namespace pc = impactkit::proofs_checks;

namespace {

/// The field of the laws::InputError that `f` throws ("" and a test failure if it throws none).
template <class F>
std::string fieldOf(F&& f) {
  try {
    f();
  } catch (const laws::InputError& e) {
    // The field survives, and what() is "<field>: <message>".
    BOOST_TEST(std::string(e.what()) == e.field() + ": " + e.message());
    return e.field();
  }
  BOOST_ERROR("no laws::InputError thrown");
  return {};
}

/// Every subcommand, as main.cpp registers them.
struct Cli {
  CLI::App app;
  Cli() {
    (void)cli::addImpactCommand(app);
    (void)cli::addCertifyCommand(app);
    (void)cli::addSimulateCommand(app);
    (void)cli::addObserveCommand(app);
    (void)cli::addExampleCommand(app);
    (void)cli::addMonteCarloCommand(app);
    (void)cli::addCheckCommand(app);
    (void)cli::addAccuracyCommand(app);
    (void)cli::addMeasureCommand(app);
    (void)cli::addLyapunovCommand(app);
    (void)cli::addPeriodicCommand(app);
    (void)cli::addContinueCommand(app);
    (void)cli::addRobustnessCommand(app);
    (void)cli::addBifurcationCommand(app);
    (void)cli::addBasinsCommand(app);
  }
  /// True when every ", "-separated flag of `flags` is an option of `command`.
  bool knows(const std::string& command, const std::string& flags) {
    const auto* sub = app.get_subcommand(command);
    std::size_t start = 0;
    for (;;) {
      const std::size_t comma = flags.find(", ", start);
      const std::string flag = flags.substr(start, comma - start);
      if (flag.rfind("--", 0) != 0 || sub->get_option_no_throw(flag) == nullptr) return false;
      if (comma == std::string::npos) return true;
      start = comma + 2;
    }
  }
};

/// The (command, field path) pairs the libraries throw for the options each command passes.
std::vector<std::pair<std::string, std::string>> thrownPaths() {
  std::vector<std::pair<std::string, std::string>> out;
  // core::validateSimulationOptions and the enum parsers: every option RunOptions sets.
  std::vector<std::string> simulation;
  auto bad = [&](auto change) {
    core::SimulationOptions o;
    change(o);
    simulation.push_back(fieldOf([&] { core::validateSimulationOptions(o); }));
  };
  bad([](auto& o) { o.integrator.rtol = 0.0; });
  bad([](auto& o) { o.integrator.atol = 1.0; });
  bad([](auto& o) { o.integrator.max_step = -1.0; });
  bad([](auto& o) { o.integrator.time_stepping.step = 0.0; });
  bad([](auto& o) { o.integrator.time_stepping.theta = 0.2; });
  bad([](auto& o) { o.dt_output = 0.0; });
  bad([](auto& o) { o.zeno_velocity_tolerance = 0.5; });
  bad([](auto& o) { o.max_events_per_second = 0; });
  simulation.push_back(
      fieldOf([] { (void)core::integrationMethodFromString("x", "integrator.method"); }));
  simulation.push_back(
      fieldOf([] { (void)core::integratorKindFromString("x", "integrator.kind"); }));
  simulation.push_back(fieldOf(
      [] { (void)core::timeSteppingSchemeFromString("x", "integrator.time_stepping.scheme"); }));
  // analysis::checkRunLimits: the output grid, the stepper's and CVODE's steps.
  const core::LinearLagrangianSystem system(core::doubleMassExample());
  std::vector<std::string> limits;
  {
    core::SimulationOptions o;
    o.dt_output = 1e-12;
    limits.push_back(fieldOf(
        [&] { analysis::checkRunLimits(analysis::estimateRun(system, 100.0, o, true, true), o); }));
    o.dt_output = 1e6;
    limits.push_back(fieldOf(
        [&] { analysis::checkRunLimits(analysis::estimateRun(system, 1e9, o, true, true), o); }));
    o.integrator.kind = core::IntegratorKind::TimeStep;
    o.integrator.time_stepping.step = 1e-4;
    limits.push_back(fieldOf(
        [&] { analysis::checkRunLimits(analysis::estimateRun(system, 1e5, o, true, true), o); }));
  }
  for (const std::string command : {"simulate", "observe", "montecarlo", "lyapunov"}) {
    for (const auto& f : simulation) out.emplace_back(command, f);
    for (const auto& f : limits) out.emplace_back(command, f);
  }
  // observe: the slave of the flags, validated as the system's.
  for (const std::string f : {"slave.q0", "slave.u0", "slave_options.law"})
    out.emplace_back("observe", f);
  // observe: the window gate and the latency compensation.
  auto gate = [&](auto change) {
    core::GatingOptions g;
    g.kind = core::GatingKind::Window;
    change(g);
    out.emplace_back("observe", fieldOf([&] { core::validateGating(g, system); }));
  };
  gate([](auto& g) { g.ratio = 0.0; });
  gate([](auto& g) { g.floor = -1.0; });
  gate([](auto& g) { g.memory = 0; });
  gate([](auto& g) { g.reopen_after = -1; });
  gate([](auto& g) { g.sync_v = -1.0; });
  out.emplace_back("observe", fieldOf([] { (void)core::gatingKindFromString("x"); }));
  for (const std::string cmd : {"observe", "robustness"}) {
    out.emplace_back(
        cmd, fieldOf([] { (void)core::gatingSwitchFromString("x", "slave_options.gating.move"); }));
    out.emplace_back(
        cmd, fieldOf([] { (void)core::gatingSwitchFromString("x", "slave_options.gating.fill"); }));
  }
  out.emplace_back("observe",
                   fieldOf([] { (void)analysis::compensateLatency(core::EventLog(1), -1.0); }));
  // analysis/run_setup.hpp: the horizon, and observe's assembly (a gate switch or D without a
  // log, no slave state), which the CLI and the Python module share.
  for (const std::string cmd : {"simulate", "observe"}) {
    core::SimulationOptions o;
    out.emplace_back(cmd, fieldOf([&] { analysis::checkRunOptions(0.0, {}, o); }));
  }
  auto setup = [&](auto change) {
    analysis::ObserveSetup s;
    change(s);
    out.emplace_back("observe", fieldOf([&] {
                       (void)analysis::observeRequest(system, s, 1.0, core::SimulationOptions{});
                     }));
  };
  setup([](auto& s) {
    s.gating.kind = core::GatingKind::Window;
    s.gating.move = true;
  });
  setup([](auto& s) {
    s.gating.kind = core::GatingKind::Window;
    s.gating.fill = true;
  });
  setup([](auto& s) { s.latency_compensation = 1e-3; });
  {
    core::SystemDescription no_slave = core::doubleMassExample();
    no_slave.slave.reset();
    const core::LinearLagrangianSystem bare(no_slave);
    analysis::ObserveSetup s;
    out.emplace_back("observe", fieldOf([&] {
                       (void)analysis::observeRequest(bare, s, 1.0, core::SimulationOptions{});
                     }));
  }
  // core::evaluateImpact (impact's --consistency-tolerance, --gamma-minus, --closed).
  {
    auto impact = [&](auto change) {
      core::SingleImpactRequest rq;
      rq.law = system.impactLaw();
      rq.gamma_minus = Eigen::Vector2d(-1.0, -1.0);
      change(rq);
      out.emplace_back("impact", fieldOf([&] { (void)core::evaluateImpact(system, rq); }));
    };
    impact([](auto& rq) { rq.consistency_tolerance = 1.0; });
    impact([](auto& rq) { rq.law.restitution = Eigen::Vector3d(0.5, 0.5, 0.5); });
    impact([](auto& rq) { rq.gamma_minus = Eigen::VectorXd::Zero(1); });
    impact([](auto& rq) { rq.closed = std::vector<int>{0, 2}; });
  }
  // core::exampleByName's variant options (--node, --beam-stop, --modes, --contacts).
  auto variant = [&](const std::string& name, auto change) {
    core::ExampleVariant v;
    change(v);
    for (const std::string cmd : {"impact", "example", "simulate"})
      out.emplace_back(cmd, fieldOf([&] { (void)core::exampleByName(name, v); }));
  };
  variant("double-mass", [](auto& v) { v.node = 1; });
  variant("beam", [](auto& v) { v.node = 3; });
  variant("beam", [](auto& v) { v.beam_stop = "loose"; });
  variant("beam", [](auto& v) { v.modes = 0; });
  variant("beam", [](auto& v) { v.contacts = 0; });
  // montecarlo: analysis::MonteCarloOptions (runMonteCarlo validates before touching --out).
  auto mc = [&](auto change) {
    analysis::MonteCarloOptions o;
    o.out = std::filesystem::temp_directory_path() / "impactkit_field_flags_unused";
    change(o);
    out.emplace_back("montecarlo",
                     fieldOf([&] { (void)analysis::runMonteCarlo(core::doubleMassExample(), o); }));
  };
  mc([](auto& o) { o.trials = 0; });
  mc([](auto& o) { o.threads = -1; });
  mc([](auto& o) { o.t_end = 0.0; });
  mc([](auto& o) { o.pairs = -1; });
  mc([](auto& o) { o.sync_tolerance = 0.5; });
  mc([](auto& o) { o.box.assign(3, {0.0, 1.0}); });
  mc([](auto& o) { o.sigma.assign(3, 1.0); });
  mc([](auto& o) {
    o.control = analysis::NegativeControl::HoldClosed;
    o.hold_contact = 7;
  });
  out.emplace_back("montecarlo", fieldOf([] { (void)analysis::parseParameterRange("x", 2); }));
  // montecarlo: the study as a whole (analysis::checkStudyLimits), its work and trials.jsonl.
  {
    const core::LinearLagrangianSystem dm(core::doubleMassExample());
    const auto per_trial = analysis::estimateRun(dm, 200.0, core::SimulationOptions{}, true, true);
    out.emplace_back("montecarlo",
                     fieldOf([&] { analysis::checkStudyLimits(per_trial, 1e9, dm.dofs()); }));
    const auto short_trial = analysis::estimateRun(dm, 1.0, core::SimulationOptions{}, true, true);
    out.emplace_back("montecarlo",
                     fieldOf([&] { analysis::checkStudyLimits(short_trial, 1e8, dm.dofs()); }));
  }
  for (const std::string f : {"monte_carlo.out", "monte_carlo.resume"})
    out.emplace_back("montecarlo", f);  // thrown once the study reads its directory
  // accuracy: the sweep, the request, and each configuration's SimulationOptions.
  out.emplace_back("accuracy", fieldOf([] {
                     (void)analysis::accuracySweep({0.0}, {}, core::SimulationOptions{});
                   }));
  out.emplace_back("accuracy", fieldOf([] {
                     (void)analysis::accuracySweep({}, {-1.0}, core::SimulationOptions{});
                   }));
  out.emplace_back("accuracy", fieldOf([] {
                     (void)analysis::accuracySweep({}, {}, core::SimulationOptions{});
                   }));
  out.emplace_back("accuracy", fieldOf([] {
                     (void)analysis::accuracySweep({1e-6}, {}, core::SimulationOptions{}, 0.0);
                   }));
  auto acc = [&](auto change) {
    analysis::AccuracyRequest rq;
    rq.t_end = 5.0;
    rq.configurations = analysis::accuracySweep({1e-6}, {}, core::SimulationOptions{});
    change(rq);
    out.emplace_back("accuracy", fieldOf([&] { analysis::validateAccuracyRequest(rq); }));
  };
  acc([](auto& rq) { rq.t_end = 0.0; });
  acc([](auto& rq) { rq.events = 0; });
  acc([](auto& rq) { rq.times = {30.0}; });
  acc([](auto& rq) { rq.horizon_dt = 0.0; });
  acc([](auto& rq) { rq.horizon_threshold = 2.0; });
  acc([](auto& rq) { rq.repeats = 0; });
  for (const std::string f : {"integrator.rtol", "integrator.atol", "integrator.time_stepping.step",
                              "t_end, dt_output", "t_end, integrator.time_stepping.step"})
    out.emplace_back("accuracy", f);
  // check, certify, impact.
  out.emplace_back("check", fieldOf([] {
                     pc::CheckSuiteOptions o;
                     o.only = {"no_such_check"};
                     (void)pc::runCheckSuite(
                         core::LinearLagrangianSystem(core::doubleMassExample()), o);
                   }));
  // check: the observer run's RunLimits, rethrown on the horizon (cli/plugin/check_run.cpp).
  out.emplace_back("check", "t_end");
  out.emplace_back("certify", fieldOf([] {
                     (void)pc::certificationDomainFromString("x", "certification.domain");
                   }));
  for (const std::string command : {"impact", "certify", "simulate"})
    out.emplace_back(command, fieldOf([] { (void)core::exampleByName("triple-mass"); }));
  for (const std::string command : {"impact", "certify"})
    out.emplace_back(command,
                     fieldOf([] { (void)laws::impactLawKindFromString("x", "impact_law.kind"); }));
  // lyapunov: analysis::LyapunovOptions, ObserverExponentOptions, the study's own options and the
  // tangent's master run (integrator kinds other than exact).
  auto lya = [&](auto change) {
    analysis::LyapunovOptions o;
    o.t_end = 100.0;
    change(o);
    out.emplace_back("lyapunov", fieldOf([&] { o.check(4); }));
  };
  lya([](auto& o) { o.transient = -1.0; });
  lya([](auto& o) { o.t_end = 0.0; });
  lya([](auto& o) { o.exponents = 9; });
  lya([](auto& o) { o.renormalise = 0.0; });
  lya([](auto& o) { o.windows = 1; });
  lya([](auto& o) { o.finite_time_intervals = 0; });
  lya([](auto& o) { o.histogram_bins = 0; });
  lya([](auto& o) { o.capture_rank_tolerance = 2.0; });
  auto obs = [&](auto change) {
    analysis::ObserverExponentOptions o;
    o.t_end = 100.0;
    change(o);
    out.emplace_back("lyapunov", fieldOf([&] { o.check(); }));
  };
  obs([](auto& o) { o.transient = -1.0; });
  obs([](auto& o) { o.interval = 0.0; });
  obs([](auto& o) { o.size = 0.5; });
  obs([](auto& o) { o.windows = 1; });
  // core::validateTangentOptions (tangent_propagator.hpp): --integrator timestep.
  out.emplace_back("lyapunov", "tangent.simulation.integrator.kind");
  for (const std::string f : {"lyapunov.checkpoint_every", "lyapunov.resume", "lyapunov.montecarlo",
                              "observer_exponent.resume"})
    out.emplace_back("lyapunov", f);  // thrown by runLyapunovStudy (options, --out, a study,
                                      // a checkpoint's observer progress)
  // measure: every parameter of the measurement model, and the horizon.
  auto meas = [&](auto change, int contacts = 2) {
    analysis::MeasurementModel m;
    change(m);
    out.emplace_back("measure", fieldOf([&] { analysis::validateMeasurementModel(m, contacts); }));
  };
  meas([](auto& m) { m.jitter = -1.0; });
  meas([](auto& m) { m.latency = -1.0; });
  meas([](auto& m) { m.clock = -1.0; });
  meas([](auto& m) { m.p_miss = 2.0; });
  meas([](auto& m) { m.dead_time = -1.0; });
  meas([](auto& m) { m.false_rate = -1.0; });
  meas([](auto& m) { m.false_contact = 5; });
  meas([](auto& m) { m.p_swap = 0.5; }, 1);
  out.emplace_back("measure", fieldOf([] { (void)analysis::jitterKindFromString("x"); }));
  out.emplace_back("measure",
                   fieldOf([] { (void)analysis::corruptEventLog(core::EventLog(1), {}, 1, 0.0); }));
  out.emplace_back("measure",
                   fieldOf([] { (void)core::integratorKindFromString("x", "integrator.kind"); }));
  // measure's run (analysis::runMeasure): the true log, the horizon, the master's integrator.
  auto run_measure = [&](auto change) {
    analysis::MeasureRequest rq;
    rq.t_end = 1.0;
    change(rq);
    const core::LinearLagrangianSystem dm(core::doubleMassExample());
    out.emplace_back("measure", fieldOf([&] { (void)analysis::runMeasure(dm, rq); }));
  };
  run_measure([](auto& rq) { rq.events_file = "/nonexistent/impactkit_true_events.csv"; });
  run_measure([](auto& rq) {
    rq.t_end.reset();
    rq.events = core::EventLog(2);
  });
  run_measure([](auto& rq) { rq.t_end = -1.0; });
  run_measure([](auto& rq) { rq.integrator = "timestep"; });
  {
    core::SystemDescription no_master = core::doubleMassExample();
    no_master.master.reset();
    const core::LinearLagrangianSystem bare(no_master);
    out.emplace_back("measure", fieldOf([&] {
                       analysis::MeasureRequest rq;
                       rq.t_end = 1.0;
                       (void)analysis::runMeasure(bare, rq);
                     }));
  }
  // periodic: analysis::PeriodicOrbitOptions (with its PoincareMapOptions and TangentOptions),
  // the transient and the guess.
  auto per = [&](auto change) {
    analysis::PeriodicOrbitOptions p;
    change(p);
    out.emplace_back("periodic", fieldOf([&] { analysis::validatePeriodicOrbitOptions(p); }));
  };
  per([](auto& p) { p.map.period_multiple = 0; });
  per([](auto& p) { p.tolerance = 0.0; });
  per([](auto& p) { p.max_iterations = 0; });
  per([](auto& p) { p.grazing_gap_tolerance = -1.0; });
  per([](auto& p) { p.grazing_velocity_tolerance = 0.0; });
  per([](auto& p) { p.map.tangent.grazing_tolerance = -1.0; });
  per([](auto& p) { p.samples_per_period = 2; });
  {
    const core::LinearLagrangianSystem osc(core::impactOscillatorExample());
    const analysis::StroboscopicMap map(osc, {});
    out.emplace_back("periodic", fieldOf([&] {
                       (void)analysis::stroboscopicTransient(map, Eigen::Vector2d(0, 0), -1);
                     }));
    out.emplace_back("periodic", fieldOf([&] {
                       (void)analysis::findPeriodicOrbit(map, Eigen::Vector3d(0, 0, 0));
                     }));
  }
  // continue: analysis::ContinuationOptions (with its PeriodicOrbitOptions), the parameter and
  // the guess.
  auto con = [&](auto change) {
    analysis::ContinuationOptions c;
    c.parameter = analysis::parseSystemParameter("omega");
    c.from = 2.5;
    c.to = 2.6;
    change(c);
    out.emplace_back("continue", fieldOf([&] { analysis::validateContinuationOptions(c); }));
  };
  con([](auto& c) { c.from = -1.0; });
  con([](auto& c) { c.to = 2.5; });
  con([](auto& c) { c.initial_step = 0.0; });
  con([](auto& c) { c.min_step = -1.0; });
  con([](auto& c) { c.max_step = 0.0; });
  con([](auto& c) { c.initial_step = 1.0; });
  con([](auto& c) { c.max_points = 1; });
  con([](auto& c) { c.corrector_tolerance = 0.0; });
  con([](auto& c) { c.location_tolerance = 0.0; });
  con([](auto& c) { c.parameter_step = 0.0; });
  con([](auto& c) { c.switch_eps = 0.0; });
  con([](auto& c) { c.grazing_measure_stop = 0.0; });
  con([](auto& c) { c.max_period_multiple = 0; });
  con([](auto& c) { c.max_branches = 0; });
  con([](auto& c) { c.orbit.map.period_multiple = 0; });
  con([](auto& c) { c.orbit.grazing_gap_tolerance = 0.0; });
  con([](auto& c) { c.orbit.grazing_velocity_tolerance = 0.0; });
  con([](auto& c) { c.orbit.map.tangent.grazing_tolerance = -1.0; });
  con([](auto& c) { c.orbit.samples_per_period = 2; });
  out.emplace_back("continue", fieldOf([] { (void)analysis::parseSystemParameter("x"); }));
  out.emplace_back("continue", fieldOf([] {
                     (void)analysis::systemParameterValue(analysis::parseSystemParameter("gap[3]"),
                                                          core::impactOscillatorExample());
                   }));
  out.emplace_back("continue", fieldOf([] {
                     analysis::ContinuationOptions c;
                     c.parameter = analysis::parseSystemParameter("omega");
                     c.from = 2.5;
                     c.to = 2.6;
                     (void)analysis::continuePeriodicOrbit(core::impactOscillatorExample(),
                                                           Eigen::Vector3d::Zero(), c);
                   }));
  // continue's study (analysis::runContinuationStudy): the guess checked on the system.
  out.emplace_back("continue", fieldOf([] {
                     analysis::ContinuationStudyRequest rq;
                     rq.parameter = "omega";
                     rq.continuation.from = 2.5;
                     rq.continuation.to = 2.6;
                     rq.guess.x0 = Eigen::Vector3d::Zero();
                     (void)analysis::runContinuationStudy(core::impactOscillatorExample(), rq);
                   }));
  // robustness: analysis::RobustnessOptions (validated before the study touches --out).
  auto rob = [&](auto change) {
    analysis::RobustnessOptions o;
    o.noise = {{"jitter", {0.0}}};
    o.out = std::filesystem::temp_directory_path() / "impactkit_field_flags_unused";
    change(o);
    out.emplace_back("robustness", fieldOf([&] {
                       (void)analysis::runRobustnessStudy(core::doubleMassExample(), o);
                     }));
  };
  rob([](auto& o) { o.noise.clear(); });
  for (const auto& kind : analysis::robustnessKinds())
    rob([&](auto& o) { o.noise = {{kind, {-1.0}}}; });
  rob([](auto& o) { o.gating.clear(); });
  rob([](auto& o) { o.gate.ratio = 0.0; });
  rob([](auto& o) { o.gate.floor = -1.0; });
  rob([](auto& o) { o.gate.memory = 0; });
  rob([](auto& o) { o.gate.reopen_after = -1; });
  rob([](auto& o) { o.gate.sync_v = -1.0; });
  rob([](auto& o) { o.trials = 0; });
  rob([](auto& o) { o.t_end = -1.0; });
  rob([](auto& o) { o.threads = -1; });
  rob([](auto& o) { o.box.assign(3, {0.0, 1.0}); });
  rob([](auto& o) { o.tail_fraction = 2.0; });
  rob([](auto& o) { o.v_sync = 0.0; });
  out.emplace_back("robustness", fieldOf([] { (void)core::gatingKindFromString("x"); }));
  for (const std::string f : {"robustness.out", "monte_carlo.resume"})
    out.emplace_back("robustness", f);  // thrown once the study reads its directory
  // bifurcation: analysis::BifurcationOptions (validated before the sweep touches --out).
  auto bif = [&](auto change) {
    analysis::BifurcationOptions o;
    o.parameter = "omega";
    o.from = 2.4;
    o.to = 2.5;
    o.values = 3;
    o.out = std::filesystem::temp_directory_path() / "impactkit_field_flags_unused";
    change(o);
    out.emplace_back("bifurcation", fieldOf([&] {
                       (void)analysis::runBifurcationDiagram(core::impactOscillatorExample(), o);
                     }));
  };
  bif([](auto& o) { o.parameter = "x"; });
  bif([](auto& o) { o.from = NAN; });
  bif([](auto& o) { o.to = 2.4; });
  bif([](auto& o) { o.values = 0; });
  bif([](auto& o) { o.transient_periods = -1; });
  bif([](auto& o) { o.sample_periods = 0; });
  bif([](auto& o) { o.up = o.down = false; });
  bif([](auto& o) { o.blocks = 0; });
  bif([](auto& o) { o.threads = -1; });
  bif([](auto& o) { o.distinct_tolerance = 0.0; });
  bif([](auto& o) { o.coordinate = "z"; });
  bif([](auto& o) { o.section = {analysis::SectionKind::Impact, 3}; });
  bif([](auto& o) { o.out.clear(); });
  out.emplace_back("bifurcation", fieldOf([] { (void)analysis::parseSection("x"); }));
  for (const std::string f : {"bifurcation.out", "monte_carlo.resume", "bifurcation.overlay"})
    out.emplace_back("bifurcation", f);  // thrown once the sweep reads its directory
  // basins: analysis::BasinOptions (validated before the grid touches --out).
  auto bas = [&](auto change) {
    analysis::BasinOptions o;
    o.out = std::filesystem::temp_directory_path() / "impactkit_field_flags_unused";
    change(o);
    out.emplace_back(
        "basins", fieldOf([&] { (void)analysis::runBasins(core::impactOscillatorExample(), o); }));
  };
  bas([](auto& o) { o.x_coordinate = "q1"; });
  bas([](auto& o) { o.y_coordinate = "z"; });
  bas([](auto& o) { o.x_hi = o.x_lo; });
  bas([](auto& o) { o.y_hi = o.y_lo; });
  bas([](auto& o) { o.nx = 0; });
  bas([](auto& o) { o.transient_periods = -1; });
  bas([](auto& o) { o.max_period = 0; });
  bas([](auto& o) { o.tolerance = 0.0; });
  bas([](auto& o) { o.threads = -1; });
  bas([](auto& o) { o.out.clear(); });
  bas([](auto& o) { o.orbits.push_back({"x", Eigen::Vector3d(0, 0, 0), 1}); });
  out.emplace_back("basins", fieldOf([] { (void)analysis::readKnownOrbit("/nonexistent.json"); }));
  for (const std::string f : {"basins.out", "monte_carlo.resume"}) out.emplace_back("basins", f);
  // The front ends' assembly of the sweeping studies (analysis/study_setup.hpp).
  analysis::BifurcationOptions bo;
  for (const char* d : {"sideways", "up"})
    out.emplace_back("bifurcation", fieldOf([&] {
                       analysis::applyBifurcationSetup({"strobe", d, "timestep"}, bo);
                     }));
  const auto oscillator = core::impactOscillatorExample();
  analysis::BasinSetup without_value;
  without_value.parameter = "omega";
  out.emplace_back("basins",
                   fieldOf([&] { (void)analysis::basinSystem(without_value, oscillator); }));
  analysis::RobustnessOptions ro;
  out.emplace_back("robustness",
                   fieldOf([&] { analysis::applyRobustnessSetup({{"x"}}, oscillator, ro); }));
  return out;
}

/// describeCurrentException on `e` thrown, for `command`.
template <class E>
cli::ErrorReport describe(const E& e, const std::string& command = "simulate") {
  try {
    throw e;
  } catch (...) {
    return cli::describeCurrentException(command);
  }
}

}  // namespace

BOOST_AUTO_TEST_CASE(input_error_keeps_its_field_path) {
  const laws::InputError e("system.M[1][2]", "is not finite");
  BOOST_TEST(e.field() == "system.M[1][2]");
  BOOST_TEST(e.message() == "is not finite");
  BOOST_TEST(std::string(e.what()) == "system.M[1][2]: is not finite");
  const laws::InputError bare("a file:3: what is wrong");
  BOOST_TEST(bare.field().empty());
  BOOST_TEST(std::string(bare.what()) == "a file:3: what is wrong");
  // The modules' types are the two bases.
  const core::ValidationError v("K", "not positive definite");
  const laws::InputError& as_input = v;
  BOOST_TEST(as_input.field() == "K");
  BOOST_TEST(std::string(as_input.what()) == "K: not positive definite");
  BOOST_CHECK_THROW(throw laws::LcpError("x"), laws::NumericalError);
  BOOST_CHECK_THROW(throw analysis::RunFailed("x", 1.0), laws::NumericalError);
  BOOST_CHECK_THROW(throw analysis::RunTooLarge("t_end, dt_output", "x"), laws::InputError);
  BOOST_CHECK_THROW(throw cli::BadInput("--node: x"), laws::InputError);
  // A field path crosses the library boundary unchanged.
  BOOST_TEST(fieldOf([] { (void)analysis::parseParameterRange("restitution=0:2", 2); }) ==
             "monte_carlo.vary");
}

BOOST_AUTO_TEST_CASE(every_thrown_path_maps_to_a_flag_of_its_command) {
  Cli c;
  const auto paths = thrownPaths();
  BOOST_TEST(paths.size() > 60u);
  for (const auto& [command, field] : paths) {
    const std::string flag = cli::flagForField(command, field);
    BOOST_TEST(!flag.empty(), command << ": " << field << " has no flag");
    BOOST_TEST(c.knows(command, flag), command << ": " << field << " -> '" << flag << "'");
  }
}

BOOST_AUTO_TEST_CASE(every_row_names_a_flag_that_exists) {
  Cli c;
  const std::vector<std::string> commands{
      "impact",  "certify",  "simulate", "observe",    "montecarlo", "check",       "accuracy",
      "measure", "lyapunov", "periodic", "robustness", "continue",   "bifurcation", "basins"};
  for (const auto& row : cli::fieldFlags()) {
    const std::string flag(row.flag);
    if (!row.command.empty()) {
      BOOST_TEST(c.knows(std::string(row.command), flag), row.command << ": " << flag);
      continue;
    }
    bool somewhere = false;
    for (const auto& command : commands) somewhere = somewhere || c.knows(command, flag);
    BOOST_TEST(somewhere, flag << " is no command's option");
  }
}

BOOST_AUTO_TEST_CASE(paths_map_part_by_part_and_per_command) {
  BOOST_TEST(cli::flagForField("simulate", "integrator.rtol") == "--rtol");
  BOOST_TEST(cli::flagForField("accuracy", "integrator.rtol") == "--rtols");
  BOOST_TEST(cli::flagForField("simulate", "t_end, dt_output") == "--t-end, --dt-output");
  BOOST_TEST(cli::flagForField("accuracy", "t_end, dt_output") == "--t-end, --horizon-dt");
  BOOST_TEST(cli::flagForField("simulate", "monte_carlo.trials").empty());
  BOOST_TEST(cli::flagForField("impact", "K").empty());
  BOOST_TEST(cli::flagForField("impact", "").empty());
}

BOOST_AUTO_TEST_CASE(error_types_become_exit_codes_in_one_place) {
  auto r = describe(laws::InputError("integrator.rtol", "must be finite and > 0"));
  BOOST_TEST(r.exit_code == cli::kBadInput);
  BOOST_TEST(r.line == "impactkit: error: --rtol: must be finite and > 0");
  r = describe(laws::InputError("integrator.rtol", "must be finite and > 0"), "accuracy");
  BOOST_TEST(r.line == "impactkit: error: --rtols: must be finite and > 0");
  r = describe(core::ValidationError("K", "not positive definite"), "impact");
  BOOST_TEST(r.exit_code == cli::kBadInput);
  BOOST_TEST(r.line == "impactkit: error: K: not positive definite");
  r = describe(analysis::RunTooLarge("t_end, dt_output", "too many samples"));
  BOOST_TEST(r.line ==
             "impactkit: error: --t-end, --dt-output: too many samples; --force runs it anyway");
  r = describe(cli::BadInput("--node: only with --example beam"));
  BOOST_TEST(r.exit_code == cli::kBadInput);
  BOOST_TEST(r.line == "impactkit: error: --node: only with --example beam");
  r = describe(std::invalid_argument("plain"));
  BOOST_TEST(r.exit_code == cli::kBadInput);
  BOOST_TEST(r.line == "impactkit: error: plain");
  r = describe(laws::LcpError("LCP solve failed"));
  BOOST_TEST(r.exit_code == cli::kNumericalFailure);
  BOOST_TEST(r.line == "impactkit: numerical failure: LCP solve failed");
  r = describe(analysis::RunFailed("CVODE failed at t = 1", 1.0));
  BOOST_TEST(r.exit_code == cli::kNumericalFailure);
  BOOST_TEST(r.line == "impactkit: numerical failure: CVODE failed at t = 1");
  r = describe(core::IoError("out: cannot create directory"));
  BOOST_TEST(r.exit_code == cli::kIoFailure);
  BOOST_TEST(r.line == "impactkit: I/O error: out: cannot create directory");
  r = describe(analysis::GnuplotError("gnuplot failed"));
  BOOST_TEST(r.exit_code == cli::kIoFailure);
  BOOST_TEST(r.line == "impactkit: figure failure: gnuplot failed");
  r = describe(
      std::filesystem::filesystem_error("x", std::make_error_code(std::errc::permission_denied)));
  BOOST_TEST(r.exit_code == cli::kIoFailure);
  cli::setPhase("running");
  r = describe(std::bad_alloc());
  BOOST_TEST(r.exit_code == cli::kOutOfMemory);
  BOOST_TEST(r.line == "impactkit: out of memory: simulate, running");
  r = describe(std::runtime_error("something else"));
  BOOST_TEST(r.exit_code == cli::kNumericalFailure);
  BOOST_TEST(r.line == "impactkit: failure: something else");
  r = describe(laws::InputError("x", std::string(700, 'a')));
  BOOST_TEST(r.line.find("characters omitted") != std::string::npos);  // one line, cut
}
