#define BOOST_TEST_MODULE analysis.gated_observer
#include <boost/test/unit_test.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <map>
#include <random>
#include <vector>

#include "impactkit/analysis/measurement_model.hpp"
#include "impactkit/core/engine/master_simulation.hpp"
#include "impactkit/core/engine/slave_simulation.hpp"
#include "impactkit/core/examples/examples.hpp"
#include "impactkit/laws/errors.hpp"

// Latency compensation and the window gate (docs/robustness.md): a slave driven by a log
// (core::simulateSlave), V (eq. 47) formed from the master's and the slave's grid samples.

using namespace impactkit;
using core::EventKind;

namespace {

core::SimulationOptions exactOptions() {
  core::SimulationOptions o;
  o.integrator.kind = core::IntegratorKind::Exact;
  return o;
}

const core::LinearLagrangianSystem& doubleMass() {
  static const core::LinearLagrangianSystem sys(core::doubleMassExample());
  return sys;
}

using Grid = std::map<double, core::Sample>;

Grid masterGrid(const core::LinearLagrangianSystem& sys, double T, core::EventLog* log) {
  Grid g;
  core::RunHooks h;
  h.on_sample = [&](const core::Sample& s) {
    if (s.kind == core::SampleKind::Grid) g.insert_or_assign(s.t, s);
  };
  auto r = core::simulateMaster(sys, *sys.description().master, T, exactOptions(), h);
  if (log != nullptr) *log = r.log;
  return g;
}

struct SlaveRun {
  Grid grid;
  core::SimulationResult result;
};

SlaveRun slaveRun(const core::LinearLagrangianSystem& sys, const core::EventLog& log, double T,
                  const core::SlaveOptions& so = {}) {
  SlaveRun run;
  core::RunHooks h;
  h.on_sample = [&](const core::Sample& s) {
    if (s.kind == core::SampleKind::Grid) run.grid.insert_or_assign(s.t, s);
  };
  run.result = core::simulateSlave(sys, log, *sys.description().slave, T, exactOptions(), so, h);
  return run;
}

/// V(t) on the common grid.
std::map<double, double> energy(const core::LinearLagrangianSystem& sys, const Grid& master,
                                const Grid& slave) {
  std::map<double, double> V;
  for (const auto& [t, m] : master) {
    const auto it = slave.find(t);
    if (it == slave.end()) continue;
    V[t] = sys.incrementalEnergy(m.q_m - it->second.q_s, m.u_m - it->second.u_s);
  }
  return V;
}

bool sameBits(const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
  return a.size() == b.size() &&
         std::memcmp(a.data(), b.data(), sizeof(double) * static_cast<std::size_t>(a.size())) == 0;
}

core::SlaveOptions gated() {
  core::SlaveOptions so;
  so.gating.kind = core::GatingKind::Window;
  return so;
}

}  // namespace

BOOST_AUTO_TEST_CASE(compensate_latency_shifts_back_and_clamps_at_zero) {
  core::EventLog log(1);
  log.append({0.25, 0, EventKind::Impact, -1.0, 0.5});
  log.append({1.0, 0, EventKind::Close, 0.0, 0.0});
  log.append({1.5, 0, EventKind::Open, 0.0, 0.0});
  const auto c = analysis::compensateLatency(log, 0.5);
  BOOST_TEST_REQUIRE(c.size() == 3u);
  BOOST_TEST(c.events()[0].t == 0.0);  // 0.25 - 0.5 < 0: applied at the slave's start
  BOOST_TEST(c.events()[1].t == 0.5);
  BOOST_TEST(c.events()[2].t == 1.0);
  BOOST_TEST(analysis::compensateLatency(log, 0.0).toCsv() == log.toCsv());
  BOOST_CHECK_THROW((void)analysis::compensateLatency(log, -1.0), laws::InputError);
  BOOST_CHECK_THROW((void)analysis::compensateLatency(log, std::nan("")), laws::InputError);
}

// A constant latency d leaves a V floor (every impact of the slave late by d: a steady error);
// compensating the known d gives back the noiseless slave. The compensated times (t + d) - d
// differ from t by at most one rounding of each operation, |dt| <= 2 ulp(t) <= 6e-14 s at t <=
// 200; the slave's error from such a shift is of order |gamma| dt in position, so its V differs
// from the noiseless V by about 2 sqrt(V) |gamma| dt ~ 1e-18 here. The tolerance 1e-12 (V + 1e-12)
// bounds that with margin and is far below the floor the latency leaves (measured: 1e-6).
BOOST_AUTO_TEST_CASE(a_known_latency_removes_the_floor_it_leaves) {
  const auto& sys = doubleMass();
  const double T = 200.0, d = 1e-4;
  core::EventLog truth;
  const Grid master = masterGrid(sys, T, &truth);
  analysis::MeasurementModel m;
  m.latency = d;
  const auto late = analysis::corruptEventLog(truth, m, 1, T + 1.0).measured;
  const auto V0 = energy(sys, master, slaveRun(sys, truth, T).grid);
  const auto Vd = energy(sys, master, slaveRun(sys, late, T).grid);
  const auto Vc = energy(sys, master, slaveRun(sys, analysis::compensateLatency(late, d), T).grid);
  BOOST_TEST_REQUIRE(V0.size() == Vc.size());
  double worst = 0.0;
  for (const auto& [t, v] : V0) {
    const double diff = std::abs(Vc.at(t) - v);
    BOOST_TEST(diff <= 1e-12 * (v + 1e-12),
               "t = " << t << ": V " << v << " compensated " << Vc.at(t));
    worst = std::max(worst, diff / (v + 1e-12));
  }
  const double t_last = V0.rbegin()->first;
  BOOST_TEST_MESSAGE("V(" << t_last << "): noiseless " << V0.at(t_last) << ", latency " << d << " "
                          << Vd.at(t_last) << ", compensated " << Vc.at(t_last)
                          << "; largest relative difference " << worst);
  // The floor: the uncompensated slave ends far above the noiseless one.
  BOOST_TEST(Vd.at(t_last) > 100.0 * V0.at(t_last));
}

// With no noise the gate accepts every impact, and the run is the plain observer's bit for bit.
BOOST_AUTO_TEST_CASE(without_noise_the_gate_accepts_everything_and_changes_nothing) {
  for (const bool beam : {false, true}) {
    const core::LinearLagrangianSystem sys(beam ? core::beamExample() : core::doubleMassExample());
    const double T = beam ? 20.0 : 100.0;
    const auto truth = core::simulateMaster(sys, *sys.description().master, T, exactOptions()).log;
    const auto plain = slaveRun(sys, truth, T);
    const auto gate = slaveRun(sys, truth, T, gated());
    BOOST_TEST(gate.result.slave.gate_rejected == 0);
    BOOST_TEST(gate.result.slave.gate_accepted > 10);
    BOOST_TEST_REQUIRE(plain.grid.size() == gate.grid.size());
    for (const auto& [t, s] : plain.grid) {
      BOOST_TEST(sameBits(s.q_s, gate.grid.at(t).q_s), "t = " << t);
      BOOST_TEST(sameBits(s.u_s, gate.grid.at(t).u_s), "t = " << t);
    }
    // The observer (master and slave together) with and without the gate: the same error state.
    core::SlaveOptions so = gated();
    const auto& d = sys.description();
    const auto o_plain = core::simulateObserver(sys, *d.master, *d.slave, T, exactOptions());
    const auto o_gate = core::simulateObserver(sys, *d.master, *d.slave, T, exactOptions(), so);
    BOOST_TEST(o_gate.slave.gate_rejected == 0);
    BOOST_TEST(sameBits(o_plain.final_state.e, o_gate.final_state.e));
    BOOST_TEST(sameBits(o_plain.final_state.v, o_gate.final_state.v));
    double worst_ratio = 0.0;  // how close an accepted impact came to the window
    for (const auto& g : gate.result.slave.gate)
      if (std::isfinite(g.window) && g.window > 0.0)
        worst_ratio = std::max(worst_ratio, std::abs(g.gap) / g.window);
    BOOST_TEST_MESSAGE((beam ? "beam" : "double mass")
                       << ": " << gate.result.slave.gate_accepted
                       << " impacts accepted, largest |g_s| / window " << worst_ratio);
  }
}

// A spurious impact where the synchronised slave is far from the contact: the plain observer
// applies it (V jumps), the gate rejects it (and the run stays the noiseless one).
BOOST_AUTO_TEST_CASE(the_gate_rejects_a_spurious_impact_far_from_the_slaves_contact) {
  const auto& sys = doubleMass();
  // An instant in [150, 160] (the slave close to synchronised) where contact 0's gap of the
  // master is large and it approaches the contact fast (the slave's impact law then gives an
  // impulse: at gamma_s,0 >= 0 it would give none): the largest -gamma_0 with the gap above half
  // its largest value there, on the output grid.
  const double T = 200.0;
  core::EventLog truth;
  const Grid master = masterGrid(sys, T, &truth);
  double g_max = 0.0;
  for (const auto& [t, s] : master)
    if (t >= 150.0 && t <= 160.0) g_max = std::max(g_max, sys.gap(s.q_m, t)(0));
  double t_far = 0.0, g_far = -1.0, approach = 0.0;
  for (const auto& [t, s] : master) {
    if (t < 150.0 || t > 160.0) continue;
    const double g = sys.gap(s.q_m, t)(0);
    const double gamma = sys.constraintVelocity(s.u_m, t)(0);
    if (g > 0.5 * g_max && -gamma > approach) {
      approach = -gamma;
      g_far = g;
      t_far = t;
    }
  }
  BOOST_TEST_REQUIRE(g_far > 0.0);
  core::EventLog corrupted(truth.contacts());
  bool added = false;
  for (const auto& e : truth.events()) {
    if (!added && e.t > t_far) {
      corrupted.append({t_far, 0, EventKind::Impact, std::nan(""), std::nan("")});
      added = true;
    }
    corrupted.append(e);
  }
  BOOST_TEST_REQUIRE(added);
  const auto V0 = energy(sys, master, slaveRun(sys, truth, T).grid);
  const auto Vp = energy(sys, master, slaveRun(sys, corrupted, T).grid);
  const auto gate = slaveRun(sys, corrupted, T, gated());
  const auto Vg = energy(sys, master, gate.grid);
  BOOST_TEST(gate.result.slave.gate_rejected == 1);
  const auto rejected = std::find_if(gate.result.slave.gate.begin(), gate.result.slave.gate.end(),
                                     [](const core::GateDecision& g) { return !g.accepted; });
  BOOST_TEST_REQUIRE((rejected != gate.result.slave.gate.end()));
  BOOST_TEST(rejected->t == t_far);
  BOOST_TEST(std::abs(rejected->gap) > rejected->window);
  const double t_last = V0.rbegin()->first;
  BOOST_TEST(Vp.at(t_last) > 1e3 * V0.at(t_last));  // the plain observer pays for it
  // The gated slave stops at the rejected instant (the exact flow restarted there): its V equals
  // the noiseless one up to the round-off of that restart; 1e-9 (V + 1e-12) bounds it.
  for (const auto& [t, v] : V0)
    BOOST_TEST(std::abs(Vg.at(t) - v) <= 1e-9 * (v + 1e-12), "t = " << t);
  BOOST_TEST_MESSAGE("spurious impact at t = " << t_far << " (g_s " << rejected->gap << ", window "
                                               << rejected->window << "): V(" << t_last
                                               << ") plain " << Vp.at(t_last) << ", gated "
                                               << Vg.at(t_last) << ", noiseless " << V0.at(t_last));
}

// The gate's lock-out and its cure (GatingOptions::reopen_after). From starts far from the
// master (the montecarlo box: each coordinate of q_s0, u_s0 uniform in +-1), without any noise,
// a gate that never reopens can reject a true impact once its V_hat has become small; the missed
// impulse then raises V (docs/robustness.md, "A missed impact") and, V_hat being fed only by
// accepted impacts, every later true impact is rejected too. With the default reopen_after = 2
// every gated slave must synchronise (V(T) <= kGatedSync V(0)).
BOOST_AUTO_TEST_CASE(a_gate_that_locks_itself_out_reopens) {
  const auto& sys = doubleMass();
  const double T = 400.0;
  // The plain observer on these starts: V(400) / V(0) below 1e-15 (measured). A reopened gate
  // loses the time it was locked out (its first two rejections, then a new warm-up), so it is
  // held to synchronisation, not to the plain observer's level: V(400) / V(0) <= 1e-6 (measured:
  // 2.4e-12 to 7.8e-8). Locked out: V stays of the order of V(0) (measured 0.8 to 2.8).
  constexpr double kPlainSync = 1e-12, kGatedSync = 1e-6, kLocked = 0.1;
  core::EventLog truth(2);
  const Grid master = masterGrid(sys, T, &truth);
  std::mt19937_64 rng(20261217);
  std::uniform_real_distribution<double> box(-1.0, 1.0);
  int locked_without_reopen = 0;
  for (int trial = 0; trial < 8; ++trial) {
    core::InitialState start = *sys.description().slave;
    for (Eigen::Index i = 0; i < start.q0.size(); ++i) start.q0(i) = box(rng);
    for (Eigen::Index i = 0; i < start.u0.size(); ++i) start.u0(i) = box(rng);
    auto run = [&](const core::SlaveOptions& so) {
      Grid g;
      core::RunHooks h;
      h.on_sample = [&](const core::Sample& smp) {
        if (smp.kind == core::SampleKind::Grid) g.insert_or_assign(smp.t, smp);
      };
      const auto r = core::simulateSlave(sys, truth, start, T, exactOptions(), so, h);
      const auto V = energy(sys, master, g);
      return std::make_pair(V.rbegin()->second / V.begin()->second, r.slave.gate_reopened);
    };
    const auto plain = run({});
    const auto reopening = run(gated());
    core::SlaveOptions never = gated();
    never.gating.reopen_after = 0;
    const auto locked = run(never);
    BOOST_TEST(plain.first <= kPlainSync, "trial " << trial << ": plain V(T)/V(0) " << plain.first);
    BOOST_TEST(reopening.first <= kGatedSync, "trial " << trial << ": gated V(T)/V(0) "
                                                       << reopening.first << ", reopened "
                                                       << reopening.second << " times");
    BOOST_TEST(reopening.second >= 1);
    if (locked.first > kLocked) ++locked_without_reopen;
    BOOST_TEST_MESSAGE("trial " << trial << ": V(T)/V(0) plain " << plain.first << ", gated "
                                << reopening.first << " (reopened " << reopening.second
                                << "), never reopening " << locked.first);
  }
  // The negative control: without reopening the lock-out happens on these starts (h20 found 4
  // of 8 on montecarlo's own draws); if it never did, this test would not test the cure.
  BOOST_TEST(locked_without_reopen >= 1);
}

BOOST_AUTO_TEST_CASE(gate_options_are_validated) {
  const auto& sys = doubleMass();
  core::GatingOptions g;
  g.ratio = 0.0;
  BOOST_CHECK_THROW(core::validateGating(g, sys), laws::InputError);
  g = {};
  g.floor = -1.0;
  BOOST_CHECK_THROW(core::validateGating(g, sys), laws::InputError);
  g = {};
  g.memory = 0;
  BOOST_CHECK_THROW(core::validateGating(g, sys), laws::InputError);
  g = {};
  g.reopen_after = -1;
  BOOST_CHECK_THROW(core::validateGating(g, sys), laws::InputError);
  BOOST_CHECK_THROW((void)core::gatingKindFromString("median"), laws::InputError);
  BOOST_TEST((core::gatingKindFromString("window") == core::GatingKind::Window));
}

// Small-jitter slope (docs/robustness.md, "Expected small-noise slopes"): each impact applied
// delta t off its true instant leaves an error linear in delta t, so the V floor grows as
// sigma^2: slope 2 of log V_floor against log sigma. V_floor: the median of V over the last
// third of the run (grid samples), per (sigma, seed); the slope is the least-squares fit of
// log10 V_floor on log10 sigma over every (sigma, seed), and the tolerance is the fit's own 95 %
// confidence interval, t_{0.975, n-2} se(slope).
namespace {

struct SlopeFit {
  double slope = 0.0, half_width = 0.0;
};

SlopeFit fitSlope(const std::vector<double>& x, const std::vector<double>& y) {
  const auto n = static_cast<double>(x.size());
  double mx = 0.0, my = 0.0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    mx += x[i] / n;
    my += y[i] / n;
  }
  double sxx = 0.0, sxy = 0.0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    sxx += (x[i] - mx) * (x[i] - mx);
    sxy += (x[i] - mx) * (y[i] - my);
  }
  const double b = sxy / sxx, a = my - b * mx;
  double ssr = 0.0;
  for (std::size_t i = 0; i < x.size(); ++i) ssr += std::pow(y[i] - a - b * x[i], 2);
  const double se = std::sqrt(ssr / (n - 2.0) / sxx);
  // Student's t, 97.5 % quantile, for the n - 2 = 7 degrees of freedom of 3 levels x 3 seeds.
  const double t975 = 2.3646;
  return {b, t975 * se};
}

SlopeFit jitterSlope(const core::LinearLagrangianSystem& sys, double T, double* noiseless) {
  core::EventLog truth;
  const Grid master = masterGrid(sys, T, &truth);
  auto floorOf = [&](const core::EventLog& log) {
    const auto V = energy(sys, master, slaveRun(sys, log, T).grid);
    std::vector<double> tail;
    for (const auto& [t, v] : V)
      if (t >= 2.0 * T / 3.0) tail.push_back(v);
    std::nth_element(tail.begin(), tail.begin() + static_cast<long>(tail.size() / 2), tail.end());
    return tail[tail.size() / 2];
  };
  *noiseless = floorOf(truth);
  std::vector<double> x, y;
  for (const double sigma : {1e-5, 1e-4, 1e-3}) {
    for (const std::uint64_t seed : {1u, 2u, 3u}) {
      analysis::MeasurementModel m;
      m.jitter = sigma;
      x.push_back(std::log10(sigma));
      y.push_back(std::log10(floorOf(analysis::corruptEventLog(truth, m, seed, T).measured)));
      BOOST_TEST_MESSAGE("sigma " << sigma << " seed " << seed << ": V floor "
                                  << std::pow(10.0, y.back()));
    }
  }
  BOOST_TEST_REQUIRE(x.size() == 9u);
  return fitSlope(x, y);
}

}  // namespace

BOOST_AUTO_TEST_CASE(the_V_floor_grows_as_sigma_squared) {
  for (const bool beam : {false, true}) {
    const core::LinearLagrangianSystem sys(beam ? core::beamExample() : core::doubleMassExample());
    // Long enough that the noiseless V is far below the smallest floor (measured: double mass
    // 300 s, beam 600 s).
    const double T = beam ? 600.0 : 300.0;
    double noiseless = 0.0;
    const SlopeFit fit = jitterSlope(sys, T, &noiseless);
    BOOST_TEST_MESSAGE((beam ? "beam" : "double mass")
                       << ": slope " << fit.slope << " +- " << fit.half_width
                       << " (95 %), noiseless floor " << noiseless);
    BOOST_TEST(std::abs(fit.slope - 2.0) <= fit.half_width);
    BOOST_TEST(fit.half_width < 0.5);  // the fit says something
  }
}

// ---------------------------------------------------------------------------------------------
// Moved times and filled-in misses (GatingOptions::move, fill; docs/robustness.md, "Moved times
// and filled-in misses").
namespace {

core::SlaveOptions gatedWith(bool move, bool fill) {
  core::SlaveOptions so = gated();
  so.gating.move = move;
  so.gating.fill = fill;
  return so;
}

double tailMedian(const std::map<double, double>& V, double from) {
  std::vector<double> tail;
  for (const auto& [t, v] : V)
    if (t >= from) tail.push_back(v);
  std::nth_element(tail.begin(), tail.begin() + static_cast<long>(tail.size() / 2), tail.end());
  return tail[tail.size() / 2];
}

}  // namespace

// A perfect sensor (the true log): filling in must change nothing. No crossing of the slave lacks
// a measured impact within its window, so nothing is filled; the only difference to the plain
// observer is that the exact flow stops at every crossing it watches (and goes on from there
// without a restart), which changes its sample grid and so the round-off. Tolerance on the slave
// state: 1e-12 absolute on every grid sample (positions and velocities are O(1); round-off of the
// flow ~1e-16 per step, amplified by the impacts).
// Moving is measured, not asserted equal: with a perfect sensor the slave's own crossing is worse
// than the measured instant (docs/robustness.md reports the numbers).
BOOST_AUTO_TEST_CASE(with_a_perfect_sensor_filling_changes_nothing_and_moving_is_measured) {
  constexpr double kStateTolerance = 1e-12;
  const auto& sys = doubleMass();
  const double T = 200.0;
  core::EventLog truth;
  const Grid master = masterGrid(sys, T, &truth);
  const auto plain = slaveRun(sys, truth, T);
  const auto Vp = energy(sys, master, plain.grid);
  for (const auto& [move, fill] :
       {std::pair{false, true}, std::pair{true, false}, std::pair{true, true}}) {
    const auto run = slaveRun(sys, truth, T, gatedWith(move, fill));
    const auto V = energy(sys, master, run.grid);
    BOOST_TEST_REQUIRE(V.size() == Vp.size());
    double worst = 0.0, worst_t = 0.0, worst_state = 0.0;
    bool identical = true;
    for (const auto& [t, s] : plain.grid) {
      const auto& o = run.grid.at(t);
      identical = identical && sameBits(s.q_s, o.q_s) && sameBits(s.u_s, o.u_s);
      worst_state = std::max({worst_state, (s.q_s - o.q_s).cwiseAbs().maxCoeff(),
                              (s.u_s - o.u_s).cwiseAbs().maxCoeff()});
      const double d = std::abs(V.at(t) - Vp.at(t)) / (Vp.at(t) + 1e-300);
      if (d > worst) {
        worst = d;
        worst_t = t;
      }
    }
    for (const auto& g : run.result.slave.gate)
      if (g.action != core::GateAction::None)
        BOOST_TEST_MESSAGE("  " << core::toString(g.action) << " t " << g.t << " contact "
                                << g.contact << " dt " << g.gap << " window " << g.window);
    const double t_last = Vp.rbegin()->first;
    BOOST_TEST_MESSAGE("perfect sensor, move "
                       << move << " fill " << fill << ": moved " << run.result.slave.gate_moved
                       << ", filled " << run.result.slave.gate_filled << ", bit-identical "
                       << identical << ", largest state difference " << worst_state
                       << ", largest relative V difference " << worst << " at t = " << worst_t
                       << "; V(" << t_last << ") " << V.at(t_last) << " against " << Vp.at(t_last));
    BOOST_TEST(run.result.slave.gate_filled == 0);
    if (!move) BOOST_TEST(worst_state <= kStateTolerance);
    if (move) BOOST_TEST(run.result.slave.gate_moved > 0);  // the rule was exercised
  }
}

// One true impact removed from a perfect log once the slave is close to synchronised (V below
// sync_v): the plain observer shows the missed impact's jump (Delta V = gamma_e^T Lambda_m +
// 1/2 Lambda_m^T G Lambda_m, docs/robustness.md), the filling gate applies the impact itself at
// its own crossing and stays at the noiseless level. Bounds: the plain jump must exceed 1e3 times
// the noiseless V there (measured below); the filled run must stay within kFillFactor of the
// noiseless V on every later grid sample (the fill is applied at the slave's crossing, which is
// off the true instant by ~ sqrt(2 c V) / |gamma|, so it leaves an error of the order of the one
// already there: a factor of order 1, 10 with margin).
BOOST_AUTO_TEST_CASE(a_filled_in_miss_restores_the_impact_the_sensor_missed) {
  constexpr double kFillFactor = 10.0;
  const auto& sys = doubleMass();
  const double T = 200.0;
  core::EventLog truth;
  const Grid master = masterGrid(sys, T, &truth);
  const auto V0 = energy(sys, master, slaveRun(sys, truth, T).grid);
  // The first impact after t = 160 alone at its instant (no other entry there).
  const auto& ev = truth.events();
  std::size_t miss = ev.size();
  for (std::size_t k = 1; k + 1 < ev.size(); ++k) {
    if (ev[k].t > 160.0 && ev[k].kind == EventKind::Impact && ev[k - 1].t != ev[k].t &&
        ev[k + 1].t != ev[k].t) {
      miss = k;
      break;
    }
  }
  BOOST_TEST_REQUIRE(miss < ev.size());
  core::EventLog missed(truth.contacts());
  for (std::size_t k = 0; k < ev.size(); ++k)
    if (k != miss) missed.append(ev[k]);
  const double t_miss = ev[miss].t;
  const auto Vp = energy(sys, master, slaveRun(sys, missed, T).grid);
  const auto fill = slaveRun(sys, missed, T, gatedWith(false, true));
  const auto Vf = energy(sys, master, fill.grid);
  BOOST_TEST(fill.result.slave.gate_filled == 1);
  double filled_at = -1.0;
  for (const auto& g : fill.result.slave.gate)
    if (g.action == core::GateAction::Filled) filled_at = g.t;
  BOOST_TEST(std::abs(filled_at - t_miss) < 1e-3);
  const auto after = V0.upper_bound(t_miss);
  BOOST_TEST_REQUIRE((after != V0.end()));
  const double t_after = after->first;
  BOOST_TEST(Vp.at(t_after) > 1e3 * V0.at(t_after));  // the plain observer's jump
  double worst = 0.0;
  for (auto it = after; it != V0.end(); ++it) {
    worst = std::max(worst, Vf.at(it->first) / it->second);
    BOOST_TEST(Vf.at(it->first) <= kFillFactor * it->second, "t = " << it->first);
  }
  BOOST_TEST_MESSAGE("impact of contact "
                     << ev[miss].contact << " at t = " << t_miss << " removed; filled at "
                     << filled_at << "; V(" << t_after << ") noiseless " << V0.at(t_after)
                     << ", plain " << Vp.at(t_after) << ", filled " << Vf.at(t_after)
                     << "; largest V_fill / V_noiseless " << worst << "; V(" << V0.rbegin()->first
                     << ") " << Vf.rbegin()->second << " against " << V0.rbegin()->second);
}

// Pure jitter: the plain observer, the gate, and the gate with moved times (and fill). Measured
// and reported (docs/robustness.md), whichever way it goes; asserted: moves happen.
BOOST_AUTO_TEST_CASE(moved_times_under_pure_jitter_are_measured) {
  const auto& sys = doubleMass();
  const double T = 300.0;
  core::EventLog truth;
  const Grid master = masterGrid(sys, T, &truth);
  for (const double sigma : {1e-5, 1e-4}) {
    for (const std::uint64_t seed : {1u, 2u}) {
      analysis::MeasurementModel m;
      m.jitter = sigma;
      const auto log = analysis::corruptEventLog(truth, m, seed, T).measured;
      const double plain = tailMedian(energy(sys, master, slaveRun(sys, log, T).grid), 200.0);
      const double gate =
          tailMedian(energy(sys, master, slaveRun(sys, log, T, gated()).grid), 200.0);
      const auto mv = slaveRun(sys, log, T, gatedWith(true, false));
      const double moved = tailMedian(energy(sys, master, mv.grid), 200.0);
      BOOST_TEST(mv.result.slave.gate_moved > 0);
      BOOST_TEST_MESSAGE("jitter " << sigma << " seed " << seed << ": median V over [200, 300] "
                                   << "plain " << plain << ", gated " << gate << ", gated + move "
                                   << moved << " (" << mv.result.slave.gate_moved << " moved, "
                                   << mv.result.slave.gate_move_dropped << " dropped)");
    }
  }
}
