#define BOOST_TEST_MODULE analysis.measurement_model
#include <boost/test/unit_test.hpp>

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <cstring>
#include <map>
#include <set>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "impactkit/analysis/measurement_model.hpp"
#include "impactkit/core/engine/master_simulation.hpp"
#include "impactkit/core/engine/slave_simulation.hpp"
#include "impactkit/core/examples/examples.hpp"

using namespace impactkit;
using analysis::EventFate;
using core::EventKind;

namespace {

core::SimulationOptions exactOptions() {
  core::SimulationOptions o;
  o.integrator.kind = core::IntegratorKind::Exact;
  return o;
}

/// The double mass's true log over [0, t_end] (exact flow): impacts on both contacts, an
/// accumulation with its close and the opening after it.
const core::EventLog& doubleMassLog() {
  static const core::EventLog log = [] {
    const core::LinearLagrangianSystem sys(core::doubleMassExample());
    return core::simulateMaster(sys, *sys.description().master, 60.0, exactOptions()).log;
  }();
  return log;
}

bool sameBits(double a, double b) {
  return std::memcmp(&a, &b, sizeof a) == 0;
}

}  // namespace

BOOST_AUTO_TEST_CASE(the_double_mass_log_has_every_kind) {
  const auto& log = doubleMassLog();
  BOOST_TEST_REQUIRE(log.size() > 40u);
  long acc = 0, close = 0;
  for (const auto& e : log.events()) {
    acc += e.kind == EventKind::Accumulation;
    close += e.kind == EventKind::Close;
  }
  BOOST_TEST(acc >= 1);
  BOOST_TEST(close >= 1);
}

BOOST_AUTO_TEST_CASE(zero_noise_is_the_identity_byte_for_byte) {
  const auto& truth = doubleMassLog();
  const auto c = analysis::corruptEventLog(truth, {}, 7, 60.0);
  BOOST_TEST(c.measured.toCsv() == truth.toCsv());
  BOOST_TEST(c.kept == static_cast<long>(truth.size()));
  for (const auto& r : c.records) BOOST_TEST((r.fate == EventFate::Kept));
}

BOOST_AUTO_TEST_CASE(same_seed_same_log_other_seed_other_log) {
  analysis::MeasurementModel m;
  m.jitter = 1e-4;
  m.p_miss = 0.1;
  m.false_rate = 0.1;
  const auto& truth = doubleMassLog();
  const auto a = analysis::corruptEventLog(truth, m, 11, 60.0);
  const auto b = analysis::corruptEventLog(truth, m, 11, 60.0);
  const auto c = analysis::corruptEventLog(truth, m, 12, 60.0);
  BOOST_TEST(a.measured.toCsv() == b.measured.toCsv());
  BOOST_TEST(analysis::recordCsv(a) == analysis::recordCsv(b));
  BOOST_TEST(a.measured.toCsv() != c.measured.toCsv());
}

BOOST_AUTO_TEST_CASE(counter_based_the_jitter_of_a_kept_event_does_not_depend_on_p_miss) {
  const auto& truth = doubleMassLog();
  analysis::MeasurementModel m;
  m.jitter = 1e-4;
  const auto base = analysis::corruptEventLog(truth, m, 5, 60.0);
  for (const double p : {0.1, 0.5}) {
    m.p_miss = p;
    const auto other = analysis::corruptEventLog(truth, m, 5, 60.0);
    BOOST_TEST_REQUIRE(other.records.size() == base.records.size());  // no spurious ones
    long compared = 0;
    for (std::size_t i = 0; i < base.records.size(); ++i) {
      if (other.records[i].fate == EventFate::DroppedMiss) continue;
      BOOST_TEST(sameBits(other.records[i].t_measured, base.records[i].t_measured));
      ++compared;
    }
    BOOST_TEST(other.missed > 0);
    BOOST_TEST(compared > 0);
  }
  // And the misses do not depend on the jitter.
  m.p_miss = 0.3;
  const auto j1 = analysis::corruptEventLog(truth, m, 5, 60.0);
  m.jitter = 1e-3;
  const auto j2 = analysis::corruptEventLog(truth, m, 5, 60.0);
  for (std::size_t i = 0; i < j1.records.size(); ++i)
    BOOST_TEST(((j1.records[i].fate == EventFate::DroppedMiss) ==
                (j2.records[i].fate == EventFate::DroppedMiss)));
}

BOOST_AUTO_TEST_CASE(latency_shifts_every_time_by_d_exactly) {
  const auto& truth = doubleMassLog();
  analysis::MeasurementModel m;
  m.latency = 2.5e-3;
  const auto c = analysis::corruptEventLog(truth, m, 1, 61.0);
  BOOST_TEST_REQUIRE(c.measured.size() == truth.size());
  for (std::size_t i = 0; i < truth.size(); ++i) {
    BOOST_TEST(sameBits(c.measured.events()[i].t, truth.events()[i].t + 2.5e-3));
    BOOST_TEST(c.measured.events()[i].contact == truth.events()[i].contact);
  }
}

BOOST_AUTO_TEST_CASE(quantisation_puts_every_time_on_the_clock_grid) {
  const auto& truth = doubleMassLog();
  analysis::MeasurementModel m;
  m.clock = 1e-4;  // a 10 kHz sampler
  m.jitter = 3e-5;
  m.latency = 1e-5;
  m.false_rate = 0.5;
  const auto c = analysis::corruptEventLog(truth, m, 3, 61.0);
  BOOST_TEST(c.spurious > 0);
  for (const auto& e : c.measured.events()) {
    const double k = std::round(e.t / m.clock);
    BOOST_TEST(sameBits(e.t, k * m.clock), "t = " << e.t);
  }
  // Without jitter: the first tick at or after t + d.
  m.jitter = 0.0;
  m.false_rate = 0.0;
  const auto q = analysis::corruptEventLog(truth, m, 3, 61.0);
  for (const auto& r : q.records) {
    BOOST_TEST(r.t_measured >= r.t_true + m.latency - 1e-15);
    BOOST_TEST(r.t_measured < r.t_true + m.latency + m.clock);
  }
}

BOOST_AUTO_TEST_CASE(jitter_has_the_stated_distribution) {
  // 2000 impacts 1 s apart (jitter 1e-3 cannot reorder them).
  core::EventLog log(1);
  const int n = 2000;
  for (int k = 0; k < n; ++k) log.append({1.0 + k, 0, EventKind::Impact, -1.0, 0.8});
  analysis::MeasurementModel m;
  m.jitter = 1e-3;
  m.jitter_kind = analysis::JitterKind::Uniform;
  const auto u = analysis::corruptEventLog(log, m, 8, 3000.0);
  double lo = 0.0, hi = 0.0;
  for (const auto& r : u.records) {
    lo = std::min(lo, r.t_measured - r.t_true);
    hi = std::max(hi, r.t_measured - r.t_true);
  }
  BOOST_TEST(lo >= -1e-3 - 1e-12);  // + the rounding of t + jitter at t <= 2001
  BOOST_TEST(hi <= 1e-3 + 1e-12);
  BOOST_TEST(lo < -0.99e-3);  // it fills it: P(no draw beyond 0.99 a) = 0.995^2000 ~ 4e-5
  BOOST_TEST(hi > 0.99e-3);
  m.jitter_kind = analysis::JitterKind::Gaussian;
  const auto g = analysis::corruptEventLog(log, m, 8, 3000.0);
  double sum = 0.0, sum2 = 0.0;
  for (const auto& r : g.records) {
    const double d = r.t_measured - r.t_true;
    sum += d;
    sum2 += d * d;
  }
  const double mean = sum / n, sd = std::sqrt(sum2 / n - mean * mean);
  // 5 standard errors: the mean's sigma / sqrt(n), the sample sd's about sigma / sqrt(2 n).
  BOOST_TEST(std::abs(mean) < 5.0 * 1e-3 / std::sqrt(n));
  BOOST_TEST(std::abs(sd / 1e-3 - 1.0) < 5.0 / std::sqrt(2.0 * n));
}

BOOST_AUTO_TEST_CASE(dead_time_drops_exactly_the_impacts_within_T_after_a_kept_one) {
  // Binary-exact times: 0 kept; 0.25 within 0.375 of it; 0.5 kept; 0.875 kept (0.375 after 0.5,
  // not within); 1.0 dropped; 1.5 kept. Contact 1 has its own sensor.
  core::EventLog log(2);
  for (double t : {0.0, 0.25, 0.5}) log.append({t, 0, EventKind::Impact, -1.0, 0.5});
  log.append({0.5, 1, EventKind::Impact, -1.0, 0.5});
  for (double t : {0.875, 1.0, 1.5}) log.append({t, 0, EventKind::Impact, -1.0, 0.5});
  analysis::MeasurementModel m;
  m.dead_time = 0.375;
  const auto c = analysis::corruptEventLog(log, m, 1, 2.0);
  std::vector<EventFate> want{
      EventFate::Kept, EventFate::DroppedDeadTime, EventFate::Kept, EventFate::Kept,
      EventFate::Kept, EventFate::DroppedDeadTime, EventFate::Kept};
  BOOST_TEST_REQUIRE(c.records.size() == want.size());
  for (std::size_t i = 0; i < want.size(); ++i) BOOST_TEST((c.records[i].fate == want[i]));

  // On the double mass, by its defining property: per contact the reported impacts are at least
  // T apart, and every dropped one lies within T after the last reported one before it.
  m.dead_time = 0.2;
  const auto& truth = doubleMassLog();
  const auto d = analysis::corruptEventLog(truth, m, 1, 60.0);
  BOOST_TEST(d.dead_time > 0);
  for (int k = 0; k < truth.contacts(); ++k) {
    double last = -1e300;
    for (const auto& r : d.records) {
      if (r.contact_true != k || r.kind != EventKind::Impact) continue;
      if (r.fate == EventFate::DroppedDeadTime) {
        BOOST_TEST(r.t_true - last < m.dead_time);
      } else {
        BOOST_TEST(r.t_true - last >= m.dead_time);
        last = r.t_true;
      }
    }
  }
}

BOOST_AUTO_TEST_CASE(spurious_rate_within_a_poisson_bound) {
  const core::EventLog empty(2);
  analysis::MeasurementModel m;
  m.false_rate = 50.0;
  const double T = 100.0, mean = 5000.0;
  const auto c = analysis::corruptEventLog(empty, m, 21, T);
  // Poisson(5000): sd 70.7; 5 sd (two-sided probability 6e-7 for a fixed seed to fall outside).
  BOOST_TEST(std::abs(static_cast<double>(c.spurious) - mean) < 5.0 * std::sqrt(mean));
  // Random contact: Binomial(n, 1/2), 5 sd.
  const auto per = c.measured.countPerContact(EventKind::Impact);
  const double n = static_cast<double>(c.spurious);
  BOOST_TEST(std::abs(static_cast<double>(per[0]) - n / 2) < 5.0 * std::sqrt(n / 4));
  BOOST_TEST(per[0] + per[1] == c.spurious);
  for (const auto& e : c.measured.events()) {
    BOOST_TEST(e.t <= T);
    BOOST_TEST(std::isnan(e.gamma_minus));
  }
  m.false_contact = 1;
  const auto g = analysis::corruptEventLog(empty, m, 21, T);
  BOOST_TEST(g.measured.countPerContact(EventKind::Impact)[1] == g.spurious);
  BOOST_TEST(g.spurious == c.spurious);  // the times do not depend on the contact draw
}

BOOST_AUTO_TEST_CASE(swaps_move_impacts_to_the_other_contact_only) {
  const auto& truth = doubleMassLog();
  analysis::MeasurementModel m;
  m.p_swap = 1.0;
  const auto c = analysis::corruptEventLog(truth, m, 2, 60.0);
  for (const auto& r : c.records) {
    if (r.kind == EventKind::Impact || r.kind == EventKind::Accumulation) {
      BOOST_TEST((r.fate == EventFate::Swapped));
      BOOST_TEST(r.contact_measured == 1 - r.contact_true);
    } else {
      BOOST_TEST(r.contact_measured == r.contact_true);
    }
  }
  m.p_swap = 0.2;
  const auto s = analysis::corruptEventLog(truth, m, 2, 60.0);
  long impacts = 0;
  for (const auto& r : s.records) impacts += r.kind == EventKind::Impact;
  const double n = static_cast<double>(impacts);
  // Impacts of one detection (the Zeno cut's impact and accumulation) swap together; the count
  // of swapped impact entries is Binomial(n, 0.2) over the detections: 5 sd.
  long swapped_impacts = 0;
  for (const auto& r : s.records)
    swapped_impacts += r.kind == EventKind::Impact && r.fate == EventFate::Swapped;
  BOOST_TEST(std::abs(static_cast<double>(swapped_impacts) - 0.2 * n) <
             5.0 * std::sqrt(n * 0.2 * 0.8));
}

BOOST_AUTO_TEST_CASE(a_closed_interval_shorter_than_the_jitter_stays_a_valid_log) {
  core::EventLog log(1);
  log.append({1.0, 0, EventKind::Impact, -1.0, 0.0});
  log.append({1.0, 0, EventKind::Accumulation, -1.0, 0.0});
  log.append({1.0, 0, EventKind::Close, 0.0, 0.0});
  log.append({1.0 + 1e-6, 0, EventKind::Open, 0.0, 0.0});
  log.append({1.0 + 2e-6, 0, EventKind::Close, 0.0, 0.0});
  log.append({1.5, 0, EventKind::Open, 0.0, 0.0});
  analysis::MeasurementModel m;
  m.jitter = 1e-3;
  m.false_rate = 2.0;
  for (std::uint64_t seed = 0; seed < 200; ++seed) {
    const auto c = analysis::corruptEventLog(log, m, seed, 2.0);  // append() checks the pairing
    // The Zeno cut's impact, accumulation and close are one detection: one measured instant.
    BOOST_TEST(sameBits(c.records[0].t_measured, c.records[1].t_measured));
    BOOST_TEST(sameBits(c.records[0].t_measured, c.records[2].t_measured));
    for (std::size_t i = 3; i < 6; ++i)
      BOOST_TEST(c.records[i].t_measured >= c.records[i - 1].t_measured);
  }
}

BOOST_AUTO_TEST_CASE(validation_names_the_field) {
  const auto expect = [](analysis::MeasurementModel m, int contacts, const std::string& what) {
    try {
      analysis::validateMeasurementModel(m, contacts);
      BOOST_TEST(false, "no error for " << what);
    } catch (const std::invalid_argument& e) {
      BOOST_TEST(std::string(e.what()).find(what) == 0u, e.what());
    }
  };
  analysis::MeasurementModel m;
  m.jitter = -1.0;
  expect(m, 2, "measurement.jitter: must be a finite number >= 0");
  m = {};
  m.latency = std::nan("");
  expect(m, 2, "measurement.latency:");
  m = {};
  m.clock = -1e-4;
  expect(m, 2, "measurement.clock:");
  m = {};
  m.p_miss = 1.5;
  expect(m, 2, "measurement.p_miss: must be in [0, 1]");
  m = {};
  m.dead_time = -1.0;
  expect(m, 2, "measurement.dead_time:");
  m = {};
  m.false_rate = -1.0;
  expect(m, 2, "measurement.false_rate:");
  m = {};
  m.p_swap = 0.1;
  expect(m, 1, "measurement.p_swap: needs at least 2 contacts");
  m = {};
  m.false_contact = 2;
  expect(m, 2, "measurement.false_contact: contact 2 does not exist");
  BOOST_CHECK_THROW((void)analysis::corruptEventLog(core::EventLog(1), {}, 1, 0.0),
                    std::invalid_argument);
}

// Missed impacts (docs/robustness.md): the master's impulse Lambda_m acts on the error alone,
// v+ = v- + M^-1 W Lambda_m, e unchanged, so
//   Delta V = gamma_e^T Lambda_m + 1/2 Lambda_m^T G Lambda_m,   gamma_e = W^T v, v = u_m - u_s
// (e = q_m - q_s, the code's convention). Elsewhere V does not increase (Theorem 1).
BOOST_AUTO_TEST_CASE(a_missed_impact_changes_V_by_the_masters_impulse_on_the_error) {
  const core::LinearLagrangianSystem sys(core::doubleMassExample());
  const auto& d = sys.description();
  const double T = 100.0;
  auto opt = exactOptions();
  const auto truth = core::simulateMaster(sys, *d.master, T, opt).log;
  analysis::MeasurementModel m;
  m.p_miss = 0.1;
  const auto c = analysis::corruptEventLog(truth, m, 4, T);
  // The missed instants at which the measured log holds nothing (a Zeno cut's close stays in the
  // log and makes the slave act there: not a pure miss).
  std::set<double> measured_times;
  for (const auto& e : c.measured.events()) measured_times.insert(e.t);
  std::vector<double> missed;
  for (const auto& r : c.records) {
    if (r.fate == EventFate::DroppedMiss && r.kind == EventKind::Impact &&
        !measured_times.contains(r.t_true) && (missed.empty() || missed.back() != r.t_true))
      missed.push_back(r.t_true);
  }
  BOOST_TEST_REQUIRE(missed.size() >= 3u);
  opt.extra_output_times = missed;
  // The master again (the same run: its log is the truth), sampled at its events and on the grid.
  std::map<double, core::Sample> before, after, master_grid;
  core::RunHooks mh;
  mh.on_sample = [&](const core::Sample& s) {
    if (s.kind == core::SampleKind::BeforeEvent) before.insert_or_assign(s.t, s);
    if (s.kind == core::SampleKind::AfterEvent) after.insert_or_assign(s.t, s);
    if (s.kind == core::SampleKind::Grid) master_grid.insert_or_assign(s.t, s);
  };
  const auto again = core::simulateMaster(sys, *d.master, T, opt, mh);
  BOOST_TEST_REQUIRE(again.log.toCsv() == truth.toCsv());
  std::map<double, core::Sample> slave_grid;
  core::RunHooks sh;
  sh.on_sample = [&](const core::Sample& s) {
    if (s.kind == core::SampleKind::Grid) slave_grid.insert_or_assign(s.t, s);
  };
  (void)core::simulateSlave(sys, c.measured, *d.slave, T, opt, {}, sh);

  const Eigen::MatrixXd& G = sys.delassus();
  int positive = 0;
  double worst_residual = 0.0;  // |Delta V - predicted| / (V- + V+)
  for (const double t : missed) {
    BOOST_TEST_REQUIRE(before.contains(t));
    BOOST_TEST_REQUIRE(after.contains(t));
    BOOST_TEST_REQUIRE(slave_grid.contains(t));
    const auto& bm = before.at(t);
    const auto& am = after.at(t);
    const auto& s = slave_grid.at(t);
    // The master's impulse from its velocity jump, M (u+ - u-) = W Lambda (eq. 10) ...
    const Eigen::VectorXd Lambda =
        sys.delassusFactor().solve(sys.W().transpose() * (am.u_m - bm.u_m));
    BOOST_TEST((sys.massInverseW() * Lambda - (am.u_m - bm.u_m)).norm() <=
               1e-12 * (am.u_m - bm.u_m).norm());
    // ... and, independently, from the impact law at the master's pre-impact velocity.
    std::vector<int> J;
    laws::ImpactLaw law = sys.impactLaw();
    for (const auto& e : truth.events()) {
      if (e.t != t) continue;
      if (e.kind == EventKind::Impact) J.push_back(e.contact);
      if (e.kind == EventKind::Accumulation) law.restitution(e.contact) = 0.0;
    }
    const auto outcome =
        laws::applyImpactLaw(law, G, sys.constraintVelocity(bm.u_m, t), laws::ContactSet(J));
    // The law's impulse and the recorded jump differ by the post-impact velocity projection
    // (contact_velocity_tolerance 1e-10 of the velocity scale) and round-off.
    BOOST_TEST((outcome.Lambda - Lambda).norm() <= 1e-9 * Lambda.norm());
    // The error before and after (the slave does not move: nothing in its log at t).
    const Eigen::VectorXd e_minus = bm.q_m - s.q_s, v_minus = bm.u_m - s.u_s;
    const Eigen::VectorXd e_plus = am.q_m - s.q_s, v_plus = am.u_m - s.u_s;
    BOOST_TEST((am.q_m - bm.q_m).norm() <= 1e-12);  // the impact's position projection only
    const double V_minus = sys.incrementalEnergy(e_minus, v_minus);
    const double V_plus = sys.incrementalEnergy(e_plus, v_plus);
    const Eigen::VectorXd gamma_e = sys.W().transpose() * v_minus;
    const double predicted = gamma_e.dot(Lambda) + 0.5 * Lambda.dot(G * Lambda);
    // Round-off of V+- (a few 1e-16 of V- + V+; measured at most 2.6e-15) and the position
    // projection's e^T K dq (|dq| <= 1e-12 checked above, here ~1e-16): 1e-12 bounds both.
    BOOST_TEST(std::abs((V_plus - V_minus) - predicted) <= 1e-12 * (V_minus + V_plus),
               "t = " << t << ": Delta V " << V_plus - V_minus << " predicted " << predicted
                      << " V- " << V_minus);
    positive += V_plus > V_minus;
    worst_residual =
        std::max(worst_residual, std::abs((V_plus - V_minus) - predicted) / (V_minus + V_plus));
    BOOST_TEST_MESSAGE("missed impact t = "
                       << t << " V- = " << V_minus << " Delta V = " << V_plus - V_minus
                       << " (1/2 L^T G L = " << 0.5 * Lambda.dot(G * Lambda) << ")");
  }
  BOOST_TEST_MESSAGE(positive << " of " << missed.size()
                              << " missed impacts increased V; largest residual " << worst_residual
                              << " (V- + V+)");

  // Between the missed impacts V does not increase: consecutive grid samples of master and
  // slave (the same instants) not straddling a missed instant (a grid sample at a missed
  // instant itself may be the master's state before or after its jump: both ends count).
  double V_prev = -1.0, t_prev = 0.0, worst = 0.0, worst_t = 0.0, V0 = -1.0;
  for (const auto& [t, ms] : master_grid) {
    if (!slave_grid.contains(t)) continue;
    const auto& ss = slave_grid.at(t);
    const double V = sys.incrementalEnergy(ms.q_m - ss.q_s, ms.u_m - ss.u_s);
    if (V0 < 0.0) V0 = V;
    bool straddles = false;
    for (const double tm : missed) straddles = straddles || (tm >= t_prev && tm <= t);
    // Dropped impacts whose instant kept a Zeno cut's close also act on the error.
    for (const auto& r : c.records)
      straddles =
          straddles || (r.fate == EventFate::DroppedMiss && r.t_true > t_prev && r.t_true <= t);
    if (V_prev >= 0.0 && !straddles && (V - V_prev) / V0 > worst) {
      worst = (V - V_prev) / V0;
      worst_t = t;
    }
    V_prev = V;
    t_prev = t;
  }
  // Two separately integrated exact flows: V's round-off is |v|_M |delta u|_M ~ 1e-16 |x|^2 of
  // the O(1) states; 1e-12 V0 bounds it with margin.
  BOOST_TEST(worst <= 1e-12,
             "largest increase between missed impacts " << worst << " V0 at t = " << worst_t);
  BOOST_TEST_MESSAGE("largest increase between missed impacts " << worst
                                                                << " V0 at t = " << worst_t);
}

// Spurious impacts (docs/robustness.md): the slave's impulse Lambda_s acts on the error alone,
// M (u_s+ - u_s-) = W Lambda_s, so v+ = v- - M^-1 W Lambda_s, e unchanged, and
//   Delta V = -gamma_e^T Lambda_s + 1/2 Lambda_s^T G Lambda_s,   gamma_e = W^T v-.
// Elsewhere V does not increase (Theorem 1: same chi for master and slave).
BOOST_AUTO_TEST_CASE(a_spurious_impact_changes_V_by_the_slaves_impulse_on_the_error) {
  const core::LinearLagrangianSystem sys(core::doubleMassExample());
  const auto& d = sys.description();
  const double T = 100.0;
  auto opt = exactOptions();
  const auto truth = core::simulateMaster(sys, *d.master, T, opt).log;
  analysis::MeasurementModel m;
  m.false_rate = 0.1;  // about 10 spurious impacts in 100 s
  const auto c = analysis::corruptEventLog(truth, m, 6, T);
  std::vector<double> spurious;
  for (const auto& r : c.records)
    if (r.fate == EventFate::Spurious) spurious.push_back(r.t_measured);
  std::sort(spurious.begin(), spurious.end());
  BOOST_TEST_REQUIRE(spurious.size() >= 3u);
  // A spurious instant inside one of the master's closed intervals (Close .. Open on some
  // contact) meets a slave clutch that may be on: the slave's impact set is then larger than the
  // reported contact. The identity holds for those too (it needs only the jump); the impact-law
  // cross-check below is made where every master contact is open.
  std::vector<std::pair<double, double>> closed;
  {
    std::vector<double> since(static_cast<std::size_t>(truth.contacts()), -1.0);
    for (const auto& e : truth.events()) {
      const auto k = static_cast<std::size_t>(e.contact);
      if (e.kind == EventKind::Close) since[k] = e.t;
      if (e.kind == EventKind::Open && since[k] >= 0.0) {
        closed.emplace_back(since[k], e.t);
        since[k] = -1.0;
      }
    }
    for (const double s : since)
      if (s >= 0.0) closed.emplace_back(s, T);
  }
  opt.extra_output_times = spurious;
  std::map<double, core::Sample> master_grid;
  core::RunHooks mh;
  mh.on_sample = [&](const core::Sample& s) {
    if (s.kind == core::SampleKind::Grid) master_grid.insert_or_assign(s.t, s);
  };
  const auto again = core::simulateMaster(sys, *d.master, T, opt, mh);
  BOOST_TEST_REQUIRE(again.log.toCsv() == truth.toCsv());
  std::map<double, core::Sample> before, after, slave_grid;
  core::RunHooks sh;
  sh.on_sample = [&](const core::Sample& s) {
    if (s.kind == core::SampleKind::BeforeEvent) before.insert_or_assign(s.t, s);
    if (s.kind == core::SampleKind::AfterEvent) after.insert_or_assign(s.t, s);
    if (s.kind == core::SampleKind::Grid) slave_grid.insert_or_assign(s.t, s);
  };
  (void)core::simulateSlave(sys, c.measured, *d.slave, T, opt, {}, sh);

  const Eigen::MatrixXd& G = sys.delassus();
  int positive = 0, law_checked = 0;
  double worst_residual = 0.0;
  for (const double t : spurious) {
    BOOST_TEST_REQUIRE(before.contains(t));
    BOOST_TEST_REQUIRE(after.contains(t));
    BOOST_TEST_REQUIRE(master_grid.contains(t));
    const auto& bs = before.at(t);
    const auto& as = after.at(t);
    const auto& ms = master_grid.at(t);
    const Eigen::VectorXd Lambda =
        sys.delassusFactor().solve(sys.W().transpose() * (as.u_s - bs.u_s));
    BOOST_TEST((sys.massInverseW() * Lambda - (as.u_s - bs.u_s)).norm() <=
               1e-12 * (1.0 + (as.u_s - bs.u_s).norm()));
    bool open = true;
    for (const auto& [a, b] : closed) open = open && !(t >= a && t <= b);
    if (open) {
      int contact = -1;
      for (const auto& e : c.measured.events())
        if (e.t == t && e.kind == EventKind::Impact) contact = e.contact;
      BOOST_TEST_REQUIRE(contact >= 0);
      const auto outcome =
          laws::applyImpactLaw(sys.impactLaw(), G, sys.constraintVelocity(bs.u_s, t),
                               laws::ContactSet(std::vector<int>{contact}));
      // As for the missed impact: the law's impulse against the recorded jump (the slave's
      // post-impact clutch projection, contact_velocity_tolerance 1e-10, and round-off).
      BOOST_TEST((outcome.Lambda - Lambda).norm() <= 1e-9 * (1e-300 + Lambda.norm()));
      ++law_checked;
    }
    const Eigen::VectorXd v_minus = ms.u_m - bs.u_s, v_plus = ms.u_m - as.u_s;
    const double V_minus = sys.incrementalEnergy(ms.q_m - bs.q_s, v_minus);
    const double V_plus = sys.incrementalEnergy(ms.q_m - as.q_s, v_plus);
    const Eigen::VectorXd gamma_e = sys.W().transpose() * v_minus;
    const double predicted = -gamma_e.dot(Lambda) + 0.5 * Lambda.dot(G * Lambda);
    // Round-off of V+- (a few 1e-16 of V- + V+): 1e-12 bounds it, as for the missed impact.
    BOOST_TEST(std::abs((V_plus - V_minus) - predicted) <= 1e-12 * (V_minus + V_plus),
               "t = " << t << ": Delta V " << V_plus - V_minus << " predicted " << predicted
                      << " V- " << V_minus);
    positive += V_plus > V_minus;
    worst_residual =
        std::max(worst_residual, std::abs((V_plus - V_minus) - predicted) / (V_minus + V_plus));
    BOOST_TEST_MESSAGE("spurious impact t = " << t << " V- = " << V_minus
                                              << " Delta V = " << V_plus - V_minus);
  }
  BOOST_TEST(law_checked >= 1);
  BOOST_TEST_MESSAGE(
      positive << " of " << spurious.size() << " spurious impacts increased V; largest residual "
               << worst_residual << " (V- + V+); impact law checked at " << law_checked);

  // Elsewhere V does not increase: consecutive grid samples not straddling a spurious instant.
  double V_prev = -1.0, t_prev = 0.0, worst = 0.0, worst_t = 0.0, V0 = -1.0;
  for (const auto& [t, ms] : master_grid) {
    if (!slave_grid.contains(t)) continue;
    const auto& ss = slave_grid.at(t);
    const double V = sys.incrementalEnergy(ms.q_m - ss.q_s, ms.u_m - ss.u_s);
    if (V0 < 0.0) V0 = V;
    bool straddles = false;
    for (const double ts : spurious) straddles = straddles || (ts >= t_prev && ts <= t);
    if (V_prev >= 0.0 && !straddles && (V - V_prev) / V0 > worst) {
      worst = (V - V_prev) / V0;
      worst_t = t;
    }
    V_prev = V;
    t_prev = t;
  }
  // The tolerance of the missed-impact test: two separately integrated exact flows.
  BOOST_TEST(worst <= 1e-12,
             "largest increase between spurious impacts " << worst << " V0 at t = " << worst_t);
}
