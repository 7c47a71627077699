// EnsembleSlaves against the per-trial engine: for every slave of an ensemble, simulateSlave
// (exact integrator) and simulateMaster at the requested instants give V (eq. 47), the
// synchronisation time (bracketed on the per-trial samples and narrowed by re-runs with output
// instants inside the bracket) and the slave's impact counts; the CVODE per-trial path agrees
// within its tolerance. Systems: the double mass, the beam, the tutorial's 3-DOF chain with
// accumulations and persistent contact (clutches), and a Newton slave (negative control).
#define BOOST_TEST_MODULE core.ensemble_slaves
#include <boost/test/unit_test.hpp>

#include <algorithm>
#include <cmath>
#include <functional>
#include <map>
#include <random>
#include <thread>

#include "core/fixtures.hpp"
#include "impactkit/core/engine/ensemble_slaves.hpp"
#include "impactkit/core/engine/master_simulation.hpp"
#include "impactkit/core/engine/slave_simulation.hpp"
#include "impactkit/core/examples/examples.hpp"

using namespace impactkit;

namespace {

// The tutorial's three-mass chain (docs/tutorial.md): two coupled stops, impact accumulations
// and persistent contact of the master.
core::SystemDescription threeDofChain() {
  core::SystemDescription s;
  s.name = "three-dof-chain";
  s.M = Eigen::MatrixXd::Identity(3, 3);
  s.C = 0.1 * Eigen::MatrixXd::Identity(3, 3);
  s.K.resize(3, 3);
  s.K << 2, -1, 0, -1, 2, -1, 0, -1, 1;
  s.W.resize(3, 2);
  s.W << 0, 0, 1, -1, 0, 1;
  s.g_r = Eigen::Vector2d(0.5, 0.3);
  s.forcing = core::HarmonicSignal(3, {core::Harmonic{Eigen::Vector3d(1.5, 0.0, 0.0), 1.2, 0.0}});
  s.gap_offset = core::HarmonicSignal(2);
  s.impact_law = {laws::ImpactLawKind::Poisson, Eigen::Vector2d(0.7, 0.7)};
  s.master = core::InitialState{Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()};
  return s;
}

struct Case {
  core::SystemDescription d;
  double t_end = 20.0;
  int slaves = 20;
  double box = 0.3;  // slave = master initial state + U(-box, box) per component
  double sync_tolerance = 1e-2;
  std::optional<laws::ImpactLawKind> law;
  int cvode_slaves = 3;
  /// The chi(t) the slaves see, from the master's log (default: the log itself).
  std::function<core::EventLog(const core::EventLog&)> chi;
  bool expect_inadmissible = false;
  bool expect_clutch = false;
};

// Every impact instant of the master becomes an impact on all contacts (chi = 1 on both): with
// coupled contacts the Newton slave's post-impact velocities leave the admissible cone.
core::EventLog allContactsImpact(const core::EventLog& log) {
  core::EventLog out(log.contacts());
  double last = -1.0;
  for (const auto& e : log.events()) {
    if (e.kind != core::EventKind::Impact || e.t == last) continue;
    last = e.t;
    for (int i = 0; i < log.contacts(); ++i)
      out.append({e.t, i, core::EventKind::Impact, e.gamma_minus, e.gamma_plus});
  }
  return out;
}

struct Ref {
  std::vector<double> V;  // at the requested instants
  long impacts = 0, inadmissible = 0, sticks = 0;
};

using StateMap = std::map<double, std::pair<Eigen::VectorXd, Eigen::VectorXd>>;

StateMap masterGrid(const core::LinearLagrangianSystem& sys, const core::InitialState& m,
                    double t_end, core::SimulationOptions o, const std::vector<double>& times) {
  o.dt_output = t_end;
  o.extra_output_times = times;
  StateMap out;
  core::RunHooks hooks;
  hooks.on_sample = [&](const core::Sample& s) {
    if (s.kind == core::SampleKind::Grid) out[s.t] = {s.q_m, s.u_m};
  };
  (void)core::simulateMaster(sys, m, t_end, o, hooks);
  return out;
}

// V of one per-trial slave at `times` (the master's grid samples there).
Ref perTrial(const core::LinearLagrangianSystem& sys, const core::EventLog& log,
             const core::InitialState& m, const core::InitialState& s, double t_end,
             core::SimulationOptions o, const core::SlaveOptions& so,
             const std::vector<double>& times) {
  // The master always by the exact flow: the log the slaves read is the exact master's, so
  // only the slave's integrator differs between the per-trial paths.
  core::SimulationOptions mo = o;
  mo.integrator.kind = core::IntegratorKind::Exact;
  const StateMap master = masterGrid(sys, m, t_end, mo, times);
  o.dt_output = t_end;
  o.extra_output_times = times;
  Ref r;
  std::map<double, double> V;
  core::RunHooks hooks;
  hooks.on_sample = [&](const core::Sample& smp) {
    if (smp.kind != core::SampleKind::Grid) return;
    const auto it = master.find(smp.t);
    BOOST_REQUIRE(it != master.end());
    V[smp.t] = sys.incrementalEnergy(it->second.first - smp.q_s, it->second.second - smp.u_s);
  };
  const auto res = core::simulateSlave(sys, log, s, t_end, o, so, hooks);
  for (double t : times) {
    const auto it = V.find(t);
    BOOST_REQUIRE_MESSAGE(it != V.end(), "no per-trial sample at t = " << t);
    r.V.push_back(it->second);
  }
  r.impacts = res.slave.impacts;
  r.inadmissible = res.slave.inadmissible_impacts;
  r.sticks = res.slave.clutch_sticks;
  return r;
}

// The per-trial sync time: the last requested instant with V > tol V0 and the next one bracket
// it; re-runs with 16 output instants inside the bracket narrow it to 1e-11 relative.
double perTrialSync(const core::LinearLagrangianSystem& sys, const core::EventLog& log,
                    const core::InitialState& m, const core::InitialState& s,
                    const core::SimulationOptions& o, const core::SlaveOptions& so,
                    const std::vector<double>& times, const std::vector<double>& V,
                    double threshold) {
  int last = -1;
  for (std::size_t k = 0; k < V.size(); ++k) {
    if (V[k] > threshold) last = static_cast<int>(k);
  }
  if (last < 0) return 0.0;
  if (last + 1 >= static_cast<int>(V.size())) return std::nan("");
  double lo = times[static_cast<std::size_t>(last)], hi = times[static_cast<std::size_t>(last) + 1];
  while (hi - lo > 1e-11 * hi) {
    std::vector<double> inner;
    for (int k = 1; k <= 16; ++k) inner.push_back(lo + (hi - lo) * k / 17.0);
    inner.erase(std::unique(inner.begin(), inner.end()), inner.end());
    const Ref r = perTrial(sys, log, m, s, hi, o, so, inner);
    double new_lo = lo, new_hi = hi;
    for (std::size_t k = 0; k < inner.size(); ++k) {
      if (r.V[k] > threshold) new_lo = inner[k];
    }
    for (std::size_t k = 0; k < inner.size(); ++k) {
      if (inner[k] > new_lo) {
        new_hi = inner[k];
        break;
      }
    }
    if (new_lo == lo && new_hi == hi) break;  // no progress at round-off
    lo = new_lo;
    hi = new_hi;
  }
  return hi;
}

void checkCase(const Case& c, const std::string& label) {
  BOOST_TEST_MESSAGE("case " << label);
  const core::LinearLagrangianSystem sys(c.d);
  const int f = sys.dofs();
  core::SimulationOptions exact;
  exact.integrator.kind = core::IntegratorKind::Exact;
  core::SlaveOptions so;
  so.law = c.law;
  const core::InitialState& mi = *c.d.master;
  const core::EnsembleMaster master = core::recordEnsembleMaster(sys, mi, c.t_end, exact);
  const core::EventLog chi = c.chi ? c.chi(master.log) : master.log;
  std::vector<double> times;
  for (int k = 0; k <= 200; ++k) times.push_back(c.t_end * k / 200.0);

  core::EnsembleOptions eo;
  eo.requested_times = times;
  eo.sync_tolerance = c.sync_tolerance;
  eo.slave = so;
  eo.simulation = exact;
  eo.record_event_energy = true;
  const core::EnsembleSlaves ens(sys, master, chi, c.t_end, eo);

  std::mt19937_64 rng(20261217);
  std::uniform_real_distribution<double> U(-c.box, c.box);
  Eigen::MatrixXd X0(2 * f, c.slaves);
  for (int j = 0; j < c.slaves; ++j) {
    for (int i = 0; i < f; ++i) {
      X0(i, j) = mi.q0(i) + U(rng);
      X0(f + i, j) = mi.u0(i) + U(rng);
    }
  }
  const auto res = ens.run(X0);
  BOOST_REQUIRE_EQUAL(res.size(), static_cast<std::size_t>(c.slaves));

  // Blocks on threads give the same numbers bit for bit.
  {
    std::vector<core::EnsembleSlaveResult> a, b;
    const int half = c.slaves / 2;
    std::thread ta([&] { a = ens.run(X0.leftCols(half)); });
    std::thread tb([&] { b = ens.run(X0.rightCols(c.slaves - half)); });
    ta.join();
    tb.join();
    for (int j = 0; j < c.slaves; ++j) {
      const auto& r =
          j < half ? a[static_cast<std::size_t>(j)] : b[static_cast<std::size_t>(j - half)];
      const auto& e = res[static_cast<std::size_t>(j)];
      BOOST_TEST(r.V_end == e.V_end);
      BOOST_TEST((r.V_at == e.V_at));
      BOOST_TEST(
          (r.sync_time == e.sync_time || (std::isnan(r.sync_time) && std::isnan(e.sync_time))));
    }
  }

  double worst_V = 0.0, worst_sync = 0.0, worst_cvode = 0.0;
  int synced = 0, left_limits = 0;
  long impacts = 0, sticks = 0, inadmissible = 0;
  for (int j = 0; j < c.slaves; ++j) {
    const auto& e = res[static_cast<std::size_t>(j)];
    BOOST_TEST_REQUIRE(e.error.empty(), "slave " << j << ": " << e.error);
    const core::InitialState si{X0.col(j).head(f), X0.col(j).tail(f)};
    const Ref r = perTrial(sys, chi, mi, si, c.t_end, exact, so, times);
    const double V0 = r.V.front();
    BOOST_TEST(std::abs(e.V0 - V0) <= 1e-10 * V0);
    for (std::size_t k = 0; k < times.size(); ++k) {
      const double d = std::abs(e.V_at[k] - r.V[k]);
      worst_V = std::max(worst_V, d / (1e-10 * std::abs(r.V[k]) + 1e-14 * V0));
      BOOST_TEST(d <= 1e-10 * std::abs(r.V[k]) + 1e-14 * V0, "slave " << j << " t = " << times[k]
                                                                      << ": ensemble " << e.V_at[k]
                                                                      << " per-trial " << r.V[k]);
    }
    BOOST_TEST(e.report.impacts == r.impacts, "slave " << j);
    BOOST_TEST(e.report.inadmissible_impacts == r.inadmissible, "slave " << j);
    BOOST_TEST(e.report.clutch_sticks == r.sticks, "slave " << j);
    impacts += r.impacts;
    sticks += r.sticks;
    inadmissible += r.inadmissible;
    const double sync_ref =
        perTrialSync(sys, chi, mi, si, exact, so, times, r.V, c.sync_tolerance * V0);
    if (std::isnan(sync_ref)) {
      BOOST_TEST(std::isnan(e.sync_time), "slave " << j << ": ensemble sync " << e.sync_time);
    } else {
      ++synced;
      const double d = std::abs(e.sync_time - sync_ref);
      worst_sync = std::max(worst_sync, d / std::max(sync_ref, 1e-300));
      BOOST_TEST(d <= 1e-9 * sync_ref,
                 "slave " << j << ": ensemble sync " << e.sync_time << " per-trial " << sync_ref);
    }
    if (j < c.cvode_slaves) {
      // CVODE (rtol 1e-10, atol 1e-12) for master and slave, as a Monte-Carlo with
      // --integrator cvode: V within 1e-6 relative + 1e-8 V0.
      core::SimulationOptions cv;
      const Ref rc = perTrial(sys, chi, mi, si, c.t_end, cv, so, times);
      for (std::size_t k = 0; k < times.size(); ++k) {
        // At an output instant that is also a log instant the exact per-trial path (and the
        // ensemble's V_at) give the right limit, CVODE's per-trial path the left one (it returns
        // the output before it takes the stop time there): compared with V before the event.
        const auto& inst = ens.logInstants();
        const auto it = std::find(inst.begin(), inst.end(), times[k]);
        if (it != inst.end()) {
          const double before = e.V_before_event[static_cast<std::size_t>(it - inst.begin())];
          ++left_limits;
          BOOST_TEST(std::abs(before - rc.V[k]) <= 1e-6 * std::abs(rc.V[k]) + 1e-8 * V0,
                     "cvode slave " << j << " t = " << times[k] << ": ensemble left limit "
                                    << before << " cvode " << rc.V[k]);
          continue;
        }
        const double d = std::abs(e.V_at[k] - rc.V[k]);
        worst_cvode = std::max(worst_cvode, d / (1e-6 * std::abs(rc.V[k]) + 1e-8 * V0));
        BOOST_TEST(d <= 1e-6 * std::abs(rc.V[k]) + 1e-8 * V0,
                   "cvode slave " << j << " t = " << times[k] << ": ensemble " << e.V_at[k]
                                  << " cvode " << rc.V[k]);
      }
      BOOST_TEST(rc.impacts == r.impacts);
    }
  }
  if (c.expect_inadmissible) BOOST_TEST(inadmissible > 0);
  if (c.expect_clutch) BOOST_TEST(sticks > 0);
  const auto count = [&](core::EventKind k) {
    long n = 0;
    for (long x : chi.countPerContact(k)) n += x;
    return n;
  };
  BOOST_TEST_MESSAGE(label << ": " << c.slaves << " slaves, " << ens.logInstants().size()
                           << " log instants (impacts " << count(core::EventKind::Impact)
                           << ", accumulations " << count(core::EventKind::Accumulation)
                           << ", closes " << count(core::EventKind::Close) << "), " << synced
                           << " synchronised, impacts " << impacts << ", clutch sticks " << sticks
                           << ", inadmissible " << inadmissible << "; worst V / tol " << worst_V
                           << ", worst sync rel " << worst_sync << ", worst cvode V / tol "
                           << worst_cvode << ", cvode left limits " << left_limits);
}

}  // namespace

BOOST_AUTO_TEST_CASE(double_mass_agrees_with_per_trial_exact) {
  Case c;
  c.d = core::doubleMassExample();
  c.t_end = 60.0;
  c.slaves = 24;
  c.box = 0.4;
  checkCase(c, "double mass");
}

BOOST_AUTO_TEST_CASE(beam_agrees_with_per_trial_exact) {
  Case c;
  c.d = core::beamExample();
  c.t_end = 20.0;
  c.slaves = 20;
  c.box = 0.01;
  c.cvode_slaves = 2;
  checkCase(c, "beam");
}

// The chain with a slow second forcing that presses mass 2 onto its stop: impact
// accumulations (Zeno cut), persistent contact of the master and the slaves' clutches.
BOOST_AUTO_TEST_CASE(three_dof_chain_with_accumulations_agrees) {
  Case c;
  c.d = threeDofChain();
  c.d.forcing =
      core::HarmonicSignal(3, {core::Harmonic{Eigen::Vector3d(1.5, 0.0, 0.0), 1.2, 0.0},
                               core::Harmonic{Eigen::Vector3d(0.0, -1.5, 0.75), 0.6, 0.0}});
  c.d.impact_law.restitution = Eigen::Vector2d(0.5, 0.5);
  c.t_end = 40.0;
  c.slaves = 20;
  c.box = 0.3;
  c.expect_clutch = true;
  checkCase(c, "three-dof chain");
}

BOOST_AUTO_TEST_CASE(coupled_three_dof_agrees) {
  Case c;
  c.d = test::coupledThreeDof();
  c.t_end = 40.0;
  c.slaves = 20;
  checkCase(c, "coupled three-dof");
}

// Negative control of Section 4.1: the Newton slave. On the double mass's own log, and on the
// chain's log with every impact on both coupled contacts, where its post-impact velocities are
// inadmissible (counted alike by both paths).
BOOST_AUTO_TEST_CASE(newton_slave_negative_control_agrees) {
  Case c;
  c.d = core::doubleMassExample();
  c.t_end = 40.0;
  c.slaves = 20;
  c.box = 0.4;
  c.law = laws::ImpactLawKind::Newton;
  c.expect_clutch = true;
  checkCase(c, "newton slave");
  Case d;
  d.d = threeDofChain();
  d.t_end = 40.0;
  d.slaves = 20;
  d.law = laws::ImpactLawKind::Newton;
  d.chi = allContactsImpact;
  d.expect_inadmissible = true;
  checkCase(d, "newton slave, impacts on both contacts");
}

// Negative control of eq. 40: chi_0 held closed from t = 10 on (Assumption A1 broken); the
// clutch stays on to the end.
BOOST_AUTO_TEST_CASE(held_closed_control_agrees) {
  Case c;
  c.d = core::doubleMassExample();
  c.t_end = 40.0;
  c.slaves = 16;
  c.box = 0.4;
  c.chi = [](const core::EventLog& log) { return core::heldClosedFrom(log, 0, 10.0); };
  c.expect_clutch = true;
  checkCase(c, "held closed");
}

BOOST_AUTO_TEST_CASE(bad_input_is_refused) {
  const core::LinearLagrangianSystem sys(core::doubleMassExample());
  core::SimulationOptions exact;
  exact.integrator.kind = core::IntegratorKind::Exact;
  const auto master = core::recordEnsembleMaster(sys, *sys.description().master, 5.0, exact);
  core::EnsembleOptions eo;
  eo.requested_times = {2.0, 1.0};
  BOOST_CHECK_THROW(core::EnsembleSlaves(sys, master, master.log, 5.0, eo), std::invalid_argument);
  eo.requested_times = {1.0, 6.0};
  BOOST_CHECK_THROW(core::EnsembleSlaves(sys, master, master.log, 5.0, eo), std::invalid_argument);
  eo.requested_times = {1.0};
  const core::EnsembleSlaves ens(sys, master, master.log, 5.0, eo);
  BOOST_CHECK_THROW((void)ens.run(Eigen::MatrixXd::Zero(3, 2)), std::invalid_argument);
  // A non-finite slave fails alone, with its time; the others run on.
  Eigen::MatrixXd X0(4, 2);
  X0.col(0) << 0.1, 0.2, 0.0, 0.0;
  X0.col(1) << std::numeric_limits<double>::infinity(), 0.0, 0.0, 0.0;
  const auto r = ens.run(X0);
  BOOST_TEST(r[0].error.empty());
  BOOST_TEST(!r[1].error.empty());
}
