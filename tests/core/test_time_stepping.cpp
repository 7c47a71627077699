#define BOOST_TEST_MODULE core.time_stepping
#include <boost/test/unit_test.hpp>

#include <cmath>
#include <limits>
#include <vector>

#include "impactkit/core/engine/master_simulation.hpp"
#include "impactkit/core/engine/slave_simulation.hpp"
#include "impactkit/core/examples/examples.hpp"
#include "impactkit/core/integrators/time_stepping.hpp"

#include "fixtures.hpp"

// The time steppers of IntegratorKind::TimeStep against independent references: the discrete
// V identity of docs/theory.md (V non-increasing at every step), the exact closed-form flow
// (IntegratorKind::Exact) before the first impact (order 2) and the exact event-driven
// integrator across impacts (order 1, event times to O(h)).

using namespace impactkit;
using core::EventKind;

namespace {

constexpr double kEps = std::numeric_limits<double>::epsilon();
/// Round-off scale of a step's V increase: 64 eps V0 (V is a sum of O(f) squares, each step a
/// few O(f) matrix-vector products on the error state).
constexpr double kRoundOffFactor = 64.0;

core::SimulationOptions timeStepOptions(double h, core::TimeSteppingScheme scheme) {
  core::SimulationOptions o;
  o.integrator.kind = core::IntegratorKind::TimeStep;
  o.integrator.time_stepping.step = h;
  o.integrator.time_stepping.scheme = scheme;
  return o;
}

core::SimulationOptions exactOptions() {
  core::SimulationOptions o;
  o.integrator.kind = core::IntegratorKind::Exact;
  return o;
}

/// V of eq. 47 at every sample (every step when dt_output = h), its largest step increase.
struct VTrace {
  explicit VTrace(const core::LinearLagrangianSystem* system) : sys(system) {}
  const core::LinearLagrangianSystem* sys = nullptr;
  double V0 = -1.0, V_prev = 0.0, V_end = 0.0, max_increase = 0.0, max_relative = 0.0;
  long samples = 0;
  void operator()(const core::Sample& s) {
    const double V = sys->incrementalEnergy(s.e, s.v);
    ++samples;
    if (V0 < 0.0) {
      V0 = V;
    } else {
      max_increase = std::max(max_increase, V - V_prev);
      if (V_prev > 0.0) max_relative = std::max(max_relative, (V - V_prev) / V_prev);
    }
    V_prev = V_end = V;
  }
};

/// 1 DOF, M = 1, spring k, damping c, harmonic force, stop at g = q + g_r >= 0, Poisson e.
core::SystemDescription forcedOneDof() {
  core::SystemDescription s;
  s.name = "one-dof";
  s.M = Eigen::MatrixXd::Identity(1, 1);
  s.C = Eigen::MatrixXd::Constant(1, 1, 0.1);
  s.K = Eigen::MatrixXd::Constant(1, 1, 1.0);
  s.W = Eigen::MatrixXd::Identity(1, 1);
  s.g_r = Eigen::VectorXd::Constant(1, 0.4);
  s.forcing =
      core::HarmonicSignal(1, {core::Harmonic{Eigen::VectorXd::Constant(1, 0.8), 1.3, 0.0}});
  s.gap_offset = core::HarmonicSignal(1);
  s.impact_law = {laws::ImpactLawKind::Poisson, Eigen::VectorXd::Constant(1, 0.7)};
  s.master = core::InitialState{Eigen::VectorXd::Constant(1, 0.2), Eigen::VectorXd::Zero(1)};
  return s;
}

// The 3-DOF chain with two coupled contacts (G_01 != 0), equal Poisson coefficients: monotone.
using test::coupledThreeDof;

std::vector<double> impactTimes(const core::EventLog& log) {
  std::vector<double> t;
  for (const auto& e : log.events()) {
    if (e.kind == EventKind::Impact) t.push_back(e.t);
  }
  return t;
}

double stateError(const core::Sample& a, const core::Sample& b) {
  return std::max((a.q_m - b.q_m).cwiseAbs().maxCoeff(), (a.u_m - b.u_m).cwiseAbs().maxCoeff());
}

/// Observed orders log2(err(h) / err(h/2)) of a halving sequence.
std::vector<double> orders(const std::vector<double>& err) {
  std::vector<double> p;
  for (std::size_t i = 1; i < err.size(); ++i) p.push_back(std::log2(err[i - 1] / err[i]));
  return p;
}

/// Least-squares slope of log(err) over log(h).
double fittedOrder(const std::vector<double>& h, const std::vector<double>& err) {
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  const double n = static_cast<double>(h.size());
  for (std::size_t i = 0; i < h.size(); ++i) {
    const double x = std::log(h[i]), y = std::log(err[i]);
    sx += x;
    sy += y;
    sxx += x * x;
    sxy += x * y;
  }
  return (n * sxy - sx * sy) / (n * sxx - sx * sx);
}

VTrace observeV(const core::LinearLagrangianSystem& sys, double t_end,
                const core::SimulationOptions& opt, core::SimulationResult* out = nullptr) {
  VTrace trace(&sys);
  core::RunHooks hooks;
  hooks.on_sample = [&trace](const core::Sample& s) { trace(s); };
  const auto& d = sys.description();
  auto r = core::simulateObserver(sys, *d.master, *d.slave, t_end, opt, {}, hooks);
  if (out != nullptr) *out = std::move(r);
  return trace;
}

}  // namespace

BOOST_AUTO_TEST_CASE(v_preserving_scheme_never_increases_V_on_the_double_mass_observer) {
  // docs/theory.md: each trapezoidal half step changes V by -(h/2) vbar^T C vbar <= 0 and the
  // midpoint impact by (gammabar_m - gammabar_s)^T (Lambda_m - Lambda_s) <= 0 (Poisson, equal
  // coefficients, diagonal G: monotone), for any h. Sampled at every step (dt_output = h).
  const core::LinearLagrangianSystem sys(core::doubleMassExample());
  for (const double h : {1e-3, 2e-2}) {
    auto opt = timeStepOptions(h, core::TimeSteppingScheme::VPreserving);
    opt.dt_output = h;
    core::SimulationResult r;
    const VTrace v = observeV(sys, 200.0, opt, &r);
    const double scale = kRoundOffFactor * kEps * v.V0;
    BOOST_TEST_MESSAGE("double mass, v-preserving, h = "
                       << h << ": V0 = " << v.V0 << ", V(200) = " << v.V_end
                       << ", largest step increase " << v.max_increase << " ("
                       << v.max_increase / (kEps * v.V0) << " eps V0), largest relative increase "
                       << v.max_relative << ", impacts " << impactTimes(r.log).size());
    BOOST_TEST(v.samples >= static_cast<long>(200.0 / h));
    BOOST_TEST(impactTimes(r.log).size() > 50u);  // the run does impact
    BOOST_TEST(v.max_increase <= scale, "h = " << h << ": " << v.max_increase << " > " << scale);
    BOOST_TEST(v.V_end < 1e-3 * v.V0);  // and the observer converges (Theorem 1)
  }
}

BOOST_AUTO_TEST_CASE(v_preserving_scheme_never_increases_V_with_coupled_contacts) {
  // Two coupled contacts (G not diagonal), generalized Poisson with equal coefficients
  // (monotone, remark after Definition 3): the same bound at every step.
  const core::LinearLagrangianSystem sys(coupledThreeDof());
  for (const double h : {1e-3, 2e-2}) {
    auto opt = timeStepOptions(h, core::TimeSteppingScheme::VPreserving);
    opt.dt_output = h;
    core::SimulationResult r;
    const VTrace v = observeV(sys, 200.0, opt, &r);
    const auto per_contact = r.log.countPerContact(EventKind::Impact);
    BOOST_TEST_MESSAGE("coupled 3-DOF, v-preserving, h = "
                       << h << ": V0 = " << v.V0 << ", V(200) = " << v.V_end
                       << ", largest step increase " << v.max_increase << " ("
                       << v.max_increase / (kEps * v.V0) << " eps V0), impacts " << per_contact[0]
                       << " + " << per_contact[1]);
    BOOST_TEST(per_contact[0] > 5);
    BOOST_TEST(per_contact[1] > 5);
    BOOST_TEST(v.max_increase <= kRoundOffFactor * kEps * v.V0);
  }
}

BOOST_AUTO_TEST_CASE(order_two_before_the_first_impact) {
  // Against the closed-form flow (the exact integrator) at T = 1.6 s, before the first impact.
  const core::LinearLagrangianSystem sys(forcedOneDof());
  const auto& x0 = *sys.description().master;
  const double T = 1.6;
  const auto ref = core::simulateMaster(sys, x0, T, exactOptions());
  BOOST_TEST_REQUIRE(impactTimes(ref.log).empty());
  const auto check = core::simulateMaster(sys, x0, 40.0, exactOptions());
  BOOST_TEST_REQUIRE(impactTimes(check.log).front() > T);
  for (const auto scheme :
       {core::TimeSteppingScheme::VPreserving, core::TimeSteppingScheme::MoreauJean}) {
    std::vector<double> err;
    for (const double h : {0.1, 0.05, 0.025, 0.0125}) {
      const auto r = core::simulateMaster(sys, x0, T, timeStepOptions(h, scheme));
      err.push_back(stateError(r.final_state, ref.final_state));
    }
    const auto p = orders(err);
    BOOST_TEST_MESSAGE(core::toString(scheme)
                       << " before the first impact: errors " << err[0] << " .. " << err[3]
                       << ", orders " << p[0] << ", " << p[1] << ", " << p[2]);
    for (double pk : p) BOOST_TEST(std::abs(pk - 2.0) < 0.15);
  }
}

BOOST_AUTO_TEST_CASE(order_one_across_impacts_and_event_times_to_order_h) {
  // Non-chaotic forced 1-DOF impact oscillator (it settles on a periodic orbit with one impact
  // per forcing period), 30 s with 6 impacts, against the exact event-driven integrator: the
  // impact times, and the position error sup over the 0.01 s grid (the position is continuous,
  // so its error is O(h) everywhere; a velocity error at a fixed time is O(h) too but depends on
  // where the impacts fell inside their steps, and near an impact it is O(1)).
  const core::LinearLagrangianSystem sys(forcedOneDof());
  const auto& x0 = *sys.description().master;
  const double T = 30.0;
  auto gridPositions = [&](const core::SimulationOptions& opt, core::SimulationResult& r) {
    std::vector<double> q;
    core::RunHooks hooks;
    hooks.on_sample = [&q](const core::Sample& s) {
      if (s.kind == core::SampleKind::Grid) q.push_back(s.q_m(0));
    };
    r = core::simulateMaster(sys, x0, T, opt, hooks);
    return q;
  };
  core::SimulationResult ref;
  const auto q_ref = gridPositions(exactOptions(), ref);
  const auto t_ref = impactTimes(ref.log);
  BOOST_TEST_REQUIRE(t_ref.size() >= 4u);
  const std::vector<double> steps{1e-3, 5e-4, 2.5e-4, 1.25e-4};
  for (const auto scheme :
       {core::TimeSteppingScheme::VPreserving, core::TimeSteppingScheme::MoreauJean}) {
    std::vector<double> err, dt_err;
    for (const double h : steps) {
      core::SimulationResult r;
      const auto q = gridPositions(timeStepOptions(h, scheme), r);
      BOOST_TEST_REQUIRE(q.size() == q_ref.size());
      double sup = 0.0;
      for (std::size_t j = 0; j < q.size(); ++j) sup = std::max(sup, std::abs(q[j] - q_ref[j]));
      err.push_back(sup);
      const auto t = impactTimes(r.log);
      BOOST_TEST_REQUIRE(t.size() == t_ref.size(), core::toString(scheme) << " h = " << h);
      double worst = 0.0;
      for (std::size_t i = 0; i < t.size(); ++i) worst = std::max(worst, std::abs(t[i] - t_ref[i]));
      dt_err.push_back(worst);
      // (d) event times to O(h): within 2 h of the exact ones
      BOOST_TEST(worst <= 2.0 * h, core::toString(scheme) << " h = " << h << ": " << worst);
    }
    const double p_state = fittedOrder(steps, err);
    const double p_time = fittedOrder(steps, dt_err);
    const auto p = orders(err);
    BOOST_TEST_MESSAGE(core::toString(scheme)
                       << " across " << t_ref.size() << " impacts: sup position errors " << err[0]
                       << " .. " << err[3] << " (orders " << p[0] << ", " << p[1] << ", " << p[2]
                       << "; fitted " << p_state << "), event-time errors " << dt_err[0] << " .. "
                       << dt_err[3] << " (fitted order " << p_time << ")");
    BOOST_TEST(std::abs(p_state - 1.0) < 0.3);
    BOOST_TEST(std::abs(p_time - 1.0) < 0.3);
  }
}

BOOST_AUTO_TEST_CASE(moreau_jean_on_the_double_mass_observer_reports_its_V_increase) {
  // Moreau-Jean does not preserve V at the discrete level (issue 5): reported, not asserted.
  const core::LinearLagrangianSystem sys(core::doubleMassExample());
  for (const double h : {1e-3, 2e-2}) {
    auto opt = timeStepOptions(h, core::TimeSteppingScheme::MoreauJean);
    opt.dt_output = h;
    const VTrace v = observeV(sys, 200.0, opt);
    BOOST_TEST_MESSAGE("double mass, moreau-jean, h = "
                       << h << ": V0 = " << v.V0 << ", V(200) = " << v.V_end
                       << ", largest step increase " << v.max_increase << " ("
                       << v.max_increase / (kEps * v.V0) << " eps V0, " << v.max_increase / v.V0
                       << " V0), largest relative step increase " << v.max_relative);
    BOOST_TEST(std::isfinite(v.V_end));
  }
}

BOOST_AUTO_TEST_CASE(the_log_reproduces_the_observers_slave) {
  // The log rule (Close/Open where the master's closed set changes) encodes the closed set of
  // every step: the slave alone, replaying the observer's log with the same step, follows the
  // observer's slave up to round-off.
  const core::LinearLagrangianSystem sys(core::doubleMassExample());
  const auto& d = sys.description();
  for (const auto scheme :
       {core::TimeSteppingScheme::VPreserving, core::TimeSteppingScheme::MoreauJean}) {
    const auto opt = timeStepOptions(1e-3, scheme);
    const auto obs = core::simulateObserver(sys, *d.master, *d.slave, 60.0, opt);
    const auto alone = core::simulateSlave(sys, obs.log, *d.slave, 60.0, opt);
    const double diff =
        std::max((obs.final_state.q_s - alone.final_state.q_s).cwiseAbs().maxCoeff(),
                 (obs.final_state.u_s - alone.final_state.u_s).cwiseAbs().maxCoeff());
    BOOST_TEST_MESSAGE(core::toString(scheme) << ": slave replay differs by " << diff);
    BOOST_TEST(obs.log.countPerContact(EventKind::Close)[0] > 0);
    BOOST_TEST(diff < 1e-9);
  }
}

BOOST_AUTO_TEST_CASE(event_cap_and_step_validation) {
  const core::LinearLagrangianSystem sys(forcedOneDof());
  auto opt = timeStepOptions(1e-3, core::TimeSteppingScheme::VPreserving);
  opt.max_events_per_second = 1;
  BOOST_CHECK_THROW((void)core::simulateMaster(sys, *sys.description().master, 30.0, opt),
                    core::SimulationError);
  opt.integrator.time_stepping.step = 0.0;
  BOOST_CHECK_THROW((void)core::simulateMaster(sys, *sys.description().master, 1.0, opt),
                    std::invalid_argument);
}

BOOST_AUTO_TEST_CASE(grid_samples_at_the_nearest_step) {
  // dt_output = 0.01 with h = 3e-3: each grid time is served by its nearest step; t_end last.
  const core::LinearLagrangianSystem sys(forcedOneDof());
  auto opt = timeStepOptions(3e-3, core::TimeSteppingScheme::VPreserving);
  std::vector<double> t;
  core::RunHooks hooks;
  hooks.on_sample = [&t](const core::Sample& s) {
    if (s.kind == core::SampleKind::Grid) t.push_back(s.t);
  };
  (void)core::simulateMaster(sys, *sys.description().master, 1.0, opt, hooks);
  BOOST_TEST_REQUIRE(t.size() == 101u);
  for (std::size_t j = 0; j + 1 < t.size(); ++j)
    BOOST_TEST(std::abs(t[j] - 0.01 * static_cast<double>(j)) <= 0.5 * 3e-3 + 1e-15);
  BOOST_TEST(t.back() == 1.0);
}

BOOST_AUTO_TEST_CASE(moreau_jean_theta_one_is_order_one_and_theta_half_order_two) {
  // Damped free 1-DOF oscillator q'' + c q' + k q = 0 whose stop (g = q + 10) is never reached,
  // against its closed form: q = exp(-s t) (q0 cos(wd t) + (u0 + s q0) / wd sin(wd t)),
  // u = exp(-s t) (u0 cos(wd t) - (s u0 + k q0) / wd sin(wd t)), s = c / 2, wd^2 = k - s^2.
  // The smooth part of Moreau-Jean is the theta method: implicit Euler (order 1) at theta = 1,
  // the trapezoidal rule (order 2) at theta = 1/2.
  const double k = 4.0, c = 0.3, q0 = 1.0, u0 = -0.5, T = 2.0;
  core::SystemDescription d = forcedOneDof();
  d.name = "free-damped-one-dof";
  d.K = Eigen::MatrixXd::Constant(1, 1, k);
  d.C = Eigen::MatrixXd::Constant(1, 1, c);
  d.g_r = Eigen::VectorXd::Constant(1, 10.0);
  d.forcing = core::HarmonicSignal(1);
  d.master = core::InitialState{Eigen::VectorXd::Constant(1, q0), Eigen::VectorXd::Constant(1, u0)};
  const core::LinearLagrangianSystem sys(d);
  const double s = 0.5 * c, wd = std::sqrt(k - s * s);
  const double qT =
      std::exp(-s * T) * (q0 * std::cos(wd * T) + (u0 + s * q0) / wd * std::sin(wd * T));
  const double uT =
      std::exp(-s * T) * (u0 * std::cos(wd * T) - (s * u0 + k * q0) / wd * std::sin(wd * T));
  for (const auto& [theta, order] : {std::pair{1.0, 1.0}, std::pair{0.5, 2.0}}) {
    auto opt = timeStepOptions(0.02, core::TimeSteppingScheme::MoreauJean);
    opt.integrator.time_stepping.theta = theta;
    std::vector<double> hs, err;
    for (const double h : {0.02, 0.01, 0.005, 0.0025}) {
      opt.integrator.time_stepping.step = h;
      const auto r = core::simulateMaster(sys, *d.master, T, opt);
      BOOST_TEST_REQUIRE(r.log.size() == 0u);  // no impact, no event
      BOOST_TEST_REQUIRE(r.final_state.t == T);
      hs.push_back(h);
      err.push_back(
          std::max(std::abs(r.final_state.q_m(0) - qT), std::abs(r.final_state.u_m(0) - uT)));
    }
    const auto p = orders(err);
    BOOST_TEST_MESSAGE("moreau-jean theta = " << theta << ": errors " << err[0] << " .. " << err[3]
                                              << ", orders " << p[0] << ", " << p[1] << ", " << p[2]
                                              << ", fitted " << fittedOrder(hs, err));
    for (double pk : p) BOOST_TEST(std::abs(pk - order) < 0.1);
  }
}
