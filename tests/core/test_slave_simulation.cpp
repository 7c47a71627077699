#define BOOST_TEST_MODULE core.slave_simulation
#include <boost/test/unit_test.hpp>

#include <cmath>
#include <sstream>

#include "impactkit/core/engine/master_simulation.hpp"
#include "impactkit/core/engine/slave_simulation.hpp"
#include "impactkit/core/examples/examples.hpp"

#include "fixtures.hpp"

using namespace impactkit;

namespace {

/// V(t) of eq. 47 from the integrated error state, with its largest increase between samples.
struct VTrace {
  explicit VTrace(const core::LinearLagrangianSystem* system) : sys(system) {}
  const core::LinearLagrangianSystem* sys = nullptr;
  double V0 = -1.0, V_prev = 0.0, V_end = 0.0, max_increase = 0.0, V_max = 0.0;
  std::vector<core::Sample> grid;
  bool keep_grid = false;
  void operator()(const core::Sample& s) {
    const double V = sys->incrementalEnergy(s.e, s.v);
    if (V0 < 0.0)
      V0 = V;
    else
      max_increase = std::max(max_increase, V - V_prev);
    V_prev = V_end = V;
    V_max = std::max(V_max, V);
    if (keep_grid && s.kind == core::SampleKind::Grid) grid.push_back(s);
  }
};

// The 3-DOF chain with two coupled contacts: G = W^T M^-1 W is not diagonal.
using test::coupledThreeDof;

}  // namespace

BOOST_AUTO_TEST_CASE(a_slave_started_on_the_master_stays_on_it_through_accumulations) {
  // Section 7: with equal initial conditions the slave's motion is an exact copy of the master's
  // (here through the accumulation near t = 18 s and the persistent contact after it).
  const core::LinearLagrangianSystem sys(core::doubleMassExample());
  const auto& m = *sys.description().master;
  VTrace trace(&sys);
  core::RunHooks hooks;
  hooks.on_sample = [&](const core::Sample& s) { trace(s); };
  const auto r = core::simulateObserver(sys, m, m, 40.0, {}, {}, hooks);
  BOOST_REQUIRE_GE(r.accumulations.size(), 1u);
  BOOST_TEST(trace.V0 == 0.0);
  BOOST_TEST(trace.V_max < 1e-20);  // round-off only: the error state starts at exactly zero
  BOOST_TEST(r.slave.impacts > 50);
}

BOOST_AUTO_TEST_CASE(double_mass_observer_synchronises_and_V_never_increases) {
  const core::LinearLagrangianSystem sys(core::doubleMassExample());
  const auto& d = sys.description();
  VTrace trace(&sys);
  core::RunHooks hooks;
  hooks.on_sample = [&](const core::Sample& s) { trace(s); };
  core::SimulationOptions opt;
  const auto r = core::simulateObserver(sys, *d.master, *d.slave, 300.0, opt, {}, hooks);
  BOOST_TEST_MESSAGE("double-mass: V0 " << trace.V0 << ", V(300) " << trace.V_end
                                        << ", max increase " << trace.max_increase);
  BOOST_TEST(trace.V_end < 1e-8 * trace.V0);
  // Theorem 1: dV <= 0. Integration error allows an increase of the order of the tolerances
  // times V's scale; the bound is rtol * V0 (measured: ~1e-17 absolute).
  BOOST_TEST(trace.max_increase <= opt.integrator.rtol * trace.V0);
  BOOST_TEST(r.slave.inadmissible_impacts == 0);  // Poisson: always kinematically consistent
  BOOST_TEST(r.slave.clutch_sticks >= 1);
}

BOOST_AUTO_TEST_CASE(beam_observer_synchronises_and_mode_3_decays_by_damping_alone) {
  const core::LinearLagrangianSystem sys(core::beamExample());
  const auto& d = sys.description();
  VTrace trace(&sys);
  trace.keep_grid = true;
  core::RunHooks hooks;
  hooks.on_sample = [&](const core::Sample& s) { trace(s); };
  core::SimulationOptions opt;
  opt.dt_output = 0.5;
  const auto r = core::simulateObserver(sys, *d.master, *d.slave, 150.0, opt, {}, hooks);
  BOOST_TEST(r.log.size() > 100u);
  BOOST_TEST(trace.V_end < 1e-4 * trace.V0);
  BOOST_TEST(trace.max_increase <= opt.integrator.rtol * trace.V0);
  // Mode 3: W_3 = 0 (the support sits at a node), so its error obeys e'' + c e' + k3 e = 0
  // (M = I): the closed-form damped oscillator from e3(0), v3(0) = 0.
  const double k3 = d.K(2, 2), c = d.C(2, 2);
  const double wn = std::sqrt(k3), zeta = c / (2 * wn), wd = wn * std::sqrt(1 - zeta * zeta);
  const double e30 = d.master->q0(2) - d.slave->q0(2);
  for (const auto& s : trace.grid) {
    const double decay = std::exp(-zeta * wn * s.t);
    const double e3 = decay * e30 * (std::cos(wd * s.t) + zeta * wn / wd * std::sin(wd * s.t));
    const double v3 = -decay * e30 * (wn * wn / wd) * std::sin(wd * s.t);
    const double V3_exact = 0.5 * v3 * v3 + 0.5 * k3 * e3 * e3;
    const double V3 = 0.5 * s.v(2) * s.v(2) + 0.5 * k3 * s.e(2) * s.e(2);
    // Integration error: a phase error growing like rtol per radian of mode 3 (w3 t = 9000 rad
    // at t = 150 s); factor 10 of safety.
    BOOST_TEST(std::abs(V3 - V3_exact) <=
               10.0 * opt.integrator.rtol * (1.0 + wn * s.t) * V3_exact + 1e-18);
  }
}

BOOST_AUTO_TEST_CASE(the_slave_replaying_the_log_follows_the_joint_observer) {
  // The slave sees only the log: replaying the master's log (also through its CSV form) gives the
  // slave trajectory of the joint run, up to the integration tolerance (the slave is a.i.s., so
  // errors do not grow).
  const core::LinearLagrangianSystem sys(core::doubleMassExample());
  const auto& d = sys.description();
  const double T = 60.0;
  const auto joint = core::simulateObserver(sys, *d.master, *d.slave, T);
  std::stringstream csv(joint.log.toCsv());
  const core::EventLog log = core::EventLog::readCsv(csv, 2, "memory");
  BOOST_REQUIRE_EQUAL(log.size(), joint.log.size());
  const auto replay = core::simulateSlave(sys, log, *d.slave, T);
  BOOST_TEST((replay.final_state.q_s - joint.final_state.q_s).cwiseAbs().maxCoeff() < 1e-7);
  BOOST_TEST((replay.final_state.u_s - joint.final_state.u_s).cwiseAbs().maxCoeff() < 1e-7);
  BOOST_TEST(replay.slave.impacts == joint.slave.impacts);
}

BOOST_AUTO_TEST_CASE(coupled_two_contact_system_with_a_monotone_law_synchronises) {
  const core::LinearLagrangianSystem sys(coupledThreeDof());
  BOOST_TEST(std::abs(sys.delassus()(0, 1)) > 0.1);  // coupled contacts
  const auto& d = sys.description();
  VTrace trace(&sys);
  core::RunHooks hooks;
  hooks.on_sample = [&](const core::Sample& s) { trace(s); };
  core::SimulationOptions opt;
  const auto r = core::simulateObserver(sys, *d.master, *d.slave, 400.0, opt, {}, hooks);
  const auto impacts = r.log.countPerContact(core::EventKind::Impact);
  BOOST_TEST_MESSAGE("3-DOF: impacts " << impacts[0] << ", " << impacts[1] << "; V0 " << trace.V0
                                       << ", V_end " << trace.V_end << ", max increase "
                                       << trace.max_increase);
  BOOST_TEST(impacts[0] > 10);
  BOOST_TEST(impacts[1] > 10);
  BOOST_TEST(trace.V_end < 1e-6 * trace.V0);
  BOOST_TEST(trace.max_increase <= opt.integrator.rtol * trace.V0);
  BOOST_TEST(r.slave.inadmissible_impacts == 0);
}

BOOST_AUTO_TEST_CASE(newton_slave_is_reported_when_its_velocities_are_inadmissible) {
  // Section 4.1: with switched constraints Newton's law may leave gamma_s+ < 0. Hand-built log
  // for the slave alone: contact 0's clutch is on (close at t = 0) while the slave recedes from
  // it (gamma_s,0 = 0.05 > 0); at t = 0.01 an impact of contact 1 (gamma_s,1 ~ -1) pushes
  // contact 0 through the coupling G_01 < 0. Newton: 0 <= Lambda ⊥ gamma+ + e gamma- >= 0 lets
  // gamma_s,0+ = -e gamma_s,0- < 0; Poisson keeps gamma_s+ >= 0 (eq. 14).
  core::SystemDescription d = coupledThreeDof();
  d.W << 1.0, 0.0, -0.6, 1.0, 0.0, 0.4;
  const core::LinearLagrangianSystem sys(d);
  BOOST_REQUIRE(sys.delassus()(0, 1) < 0.0);
  std::stringstream csv("t,contact,kind\n0,0,close\n0.01,1,impact\n0.5,0,open\n");
  const core::EventLog log = core::EventLog::readCsv(csv, 2, "hand-built");
  // u_s with W^T u_s = (0.05, -1): W is 3x2 of full rank, take the least-norm solution.
  const Eigen::VectorXd u0 =
      d.W * (d.W.transpose() * d.W).ldlt().solve(Eigen::Vector2d(0.05, -1.0));
  const core::InitialState slave{Eigen::Vector3d(0.0, 0.0, 0.0), u0};
  core::SlaveOptions newton;
  newton.law = laws::ImpactLawKind::Newton;
  const auto rn = core::simulateSlave(sys, log, slave, 1.0, {}, newton);
  BOOST_TEST(rn.slave.impacts == 1);
  BOOST_TEST(rn.slave.inadmissible_impacts == 1);
  BOOST_TEST(rn.slave.first_inadmissible_t == 0.01);
  BOOST_TEST(rn.slave.worst_inadmissible_gamma < -0.01);
  const auto rp = core::simulateSlave(sys, log, slave, 1.0, {}, core::SlaveOptions{});
  BOOST_TEST(rp.slave.impacts == 1);
  BOOST_TEST(rp.slave.inadmissible_impacts == 0);
}

BOOST_AUTO_TEST_CASE(the_observers_master_is_the_master_alone) {
  // Issue 14: nothing of the slave feeds back into the master. simulateObserver's event log and
  // master samples equal simulateMaster's bit for bit (CVODE and the exact flow; the double
  // mass over 200 s, through its accumulation and persistent contact, and the coupled chain).
  // Before the master ran alone, the double mass had 253 events in the observer against 207.
  struct Track {
    std::vector<double> t, x;
    std::vector<int> kind;
    void add(const core::Sample& s) {
      t.push_back(s.t);
      kind.push_back(static_cast<int>(s.kind));
      x.insert(x.end(), s.q_m.data(), s.q_m.data() + s.q_m.size());
      x.insert(x.end(), s.u_m.data(), s.u_m.data() + s.u_m.size());
    }
  };
  for (const auto& description : {core::doubleMassExample(), coupledThreeDof()}) {
    const core::LinearLagrangianSystem sys(description);
    const auto& d = sys.description();
    for (const auto kind : {core::IntegratorKind::Cvode, core::IntegratorKind::Exact}) {
      core::SimulationOptions opt;
      opt.integrator.kind = kind;
      Track alone, observed;
      core::RunHooks ha, ho;
      ha.on_sample = [&](const core::Sample& s) { alone.add(s); };
      ho.on_sample = [&](const core::Sample& s) { observed.add(s); };
      std::vector<core::Event> streamed;
      ho.on_event = [&](const core::Event& e) { streamed.push_back(e); };
      const auto m = core::simulateMaster(sys, *d.master, 200.0, opt, ha);
      const auto o = core::simulateObserver(sys, *d.master, *d.slave, 200.0, opt, {}, ho);
      BOOST_TEST_MESSAGE(d.name << ", " << core::toString(kind) << ": " << m.log.size()
                                << " master events, " << o.log.size() << " in the observer");
      BOOST_TEST(m.log.size() > 30u);
      BOOST_TEST((m.log.toCsv() == o.log.toCsv()));
      BOOST_TEST(streamed.size() == m.log.size());
      BOOST_TEST(m.accumulations.size() == o.accumulations.size());
      BOOST_TEST((alone.t == observed.t));
      BOOST_TEST((alone.kind == observed.kind));
      BOOST_TEST((alone.x == observed.x));
      BOOST_TEST((m.final_state.q_m == o.final_state.q_m));
      BOOST_TEST((o.final_state.q_s == o.final_state.q_m - o.final_state.e));
    }
  }
}
