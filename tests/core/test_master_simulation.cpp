#define BOOST_TEST_MODULE core.master_simulation
#include <boost/math/tools/roots.hpp>
#include <boost/test/unit_test.hpp>

#include <Eigen/Dense>
#include <cmath>
#include <complex>
#include <numbers>
#include <unsupported/Eigen/MatrixFunctions>

#include "impactkit/core/engine/master_simulation.hpp"
#include "impactkit/core/examples/examples.hpp"
#include "impactkit/laws/impact_map.hpp"

using namespace impactkit;
using core::EventKind;

namespace {

/// 1 DOF, M = 1, spring k, damping c, constant or harmonic force, stop at g = q + g_r >= 0.
core::SystemDescription oneDof(double k, double c, core::HarmonicSignal forcing, double g_r,
                               double e, double q0, double u0) {
  core::SystemDescription s;
  s.name = "one-dof";
  s.M = Eigen::MatrixXd::Identity(1, 1);
  s.C = Eigen::MatrixXd::Constant(1, 1, c);
  s.K = Eigen::MatrixXd::Constant(1, 1, k);
  s.W = Eigen::MatrixXd::Identity(1, 1);
  s.g_r = Eigen::VectorXd::Constant(1, g_r);
  s.forcing = std::move(forcing);
  s.gap_offset = core::HarmonicSignal(1);
  s.impact_law = {laws::ImpactLawKind::Poisson, Eigen::VectorXd::Constant(1, e)};
  s.master = core::InitialState{Eigen::VectorXd::Constant(1, q0), Eigen::VectorXd::Constant(1, u0)};
  s.allow_undamped = c == 0.0;
  return s;
}

std::vector<core::Event> eventsOf(const core::EventLog& log, EventKind kind) {
  std::vector<core::Event> out;
  for (const auto& e : log.events()) {
    if (e.kind == kind) out.push_back(e);
  }
  return out;
}

/// Closed-form flight of x'' + c x' + k x = F0 cos(w t) from (t0, x0, v0): x(t).
struct ForcedFlight {
  double k, c, F0, w, t0, x0, v0;
  [[nodiscard]] std::complex<double> H() const {
    return 1.0 / std::complex<double>(k - w * w, c * w);
  }
  [[nodiscard]] double particular(double t) const {
    return (H() * F0 * std::exp(std::complex<double>(0, w * t))).real();
  }
  [[nodiscard]] double particularRate(double t) const {
    return (H() * F0 * std::complex<double>(0, w) * std::exp(std::complex<double>(0, w * t)))
        .real();
  }
  // Homogeneous part with (x0 - xp(t0), v0 - vp(t0)) at t0 (underdamped).
  [[nodiscard]] double x(double t) const {
    const double wn = std::sqrt(k), zeta = c / (2 * wn), wd = wn * std::sqrt(1 - zeta * zeta);
    const double a = x0 - particular(t0), b = v0 - particularRate(t0), s = t - t0;
    const double B = (b + zeta * wn * a) / wd;
    return std::exp(-zeta * wn * s) * (a * std::cos(wd * s) + B * std::sin(wd * s)) + particular(t);
  }
  [[nodiscard]] double v(double t) const {
    const double h = 1e-6;  // only used for the impact velocity: central difference of x is
    return (x(t + h) - x(t - h)) / (2 * h);  // accurate to ~1e-12 here, far below what is tested
  }
};

/// First root of x in (t_lo, t_hi], found by scanning and TOMS 748.
double firstRoot(const ForcedFlight& fl, double g_r, double t_lo, double t_hi) {
  auto g = [&](double t) { return fl.x(t) + g_r; };
  const double dt = 1e-3;
  double a = t_lo + 1e-9;
  while (a < t_hi) {
    const double b = a + dt;
    if (g(a) > 0 && g(b) <= 0) {
      boost::uintmax_t it = 200;
      auto r = boost::math::tools::toms748_solve(g, a, b,
                                                 boost::math::tools::eps_tolerance<double>(52), it);
      return 0.5 * (r.first + r.second);
    }
    a = b;
  }
  return std::numeric_limits<double>::quiet_NaN();
}

}  // namespace

BOOST_AUTO_TEST_CASE(bouncing_mass_through_accumulation_into_persistent_contact) {
  // x'' = -w^2 (x + d) in flight (spring k = w^2, constant force -k d pressing onto the stop
  // x = 0); no damping. From x = 0 with speed v the flight lasts tau(v) = 2 atan(v / (w d)) / w
  // and ends with speed v: impact velocities e^k v1, times t_{k+1} = t_k + tau(e^k v1), and the
  // accumulation time t_inf = t1 + sum_k tau(e^k v1), all in closed form.
  const double w = 2.0, d = 0.5, h = 0.3, e = 0.6;
  const double k = w * w;
  core::HarmonicSignal push(1, {core::Harmonic{Eigen::VectorXd::Constant(1, -k * d), 0.0, 0.0}});
  const core::LinearLagrangianSystem sys(oneDof(k, 0.0, push, 0.0, e, h, 0.0));
  const auto r = core::simulateMaster(sys, *sys.description().master, 5.0);

  const double t1 = std::acos(d / (h + d)) / w;
  const double v1 = (h + d) * w * std::sin(w * t1);
  std::vector<double> times{t1}, speeds{v1};
  double t_inf = t1;
  for (int n = 1; n < 2000; ++n) {
    const double v = v1 * std::pow(e, n);
    const double tau = 2.0 * std::atan(v / (w * d)) / w;
    t_inf += tau;
    times.push_back(times.back() + tau);
    speeds.push_back(v);
  }
  const auto impacts = eventsOf(r.log, EventKind::Impact);
  BOOST_REQUIRE_GE(impacts.size(), 10u);
  // Accuracy bound from the tolerances: a relative error rtol on the (fast) first flight, and a
  // position error of atol at an impact, which changes the bounce energy v^2 / 2 by a * atol
  // (a = k d the pulling acceleration), i.e. the speed by a atol / v; a speed error dv changes
  // the next flight's duration by 2 dv / a. So the admissible errors grow as the bounces shrink;
  // the bound has a safety factor 10 (the measured errors are 2-5x below it).
  const core::IntegratorOptions tol;
  const double a = k * d;
  double t_tol = 10.0 * tol.rtol * t1;
  for (std::size_t i = 0; i + 1 < impacts.size(); ++i) {  // the last one is the cut
    const double v_tol = 10.0 * (tol.rtol * v1 + a * tol.atol / speeds[i]);
    BOOST_TEST(std::abs(impacts[i].t - times[i]) <= t_tol);
    BOOST_TEST(std::abs(-impacts[i].gamma_minus - speeds[i]) <= v_tol);
    BOOST_TEST(std::abs(impacts[i].gamma_plus - e * speeds[i]) <= v_tol);
    t_tol += 2.0 * v_tol / a;
  }
  BOOST_REQUIRE_EQUAL(r.accumulations.size(), 1u);
  const auto& acc = r.accumulations.front();
  BOOST_TEST(acc.t_cut <= t_inf);
  // t_limit extrapolates the last intervals, each known to the time bound above.
  BOOST_TEST(std::abs(acc.t_limit - t_inf) < 2.0 * t_tol / (1.0 - e));
  BOOST_TEST(acc.impacts == static_cast<int>(impacts.size()));
  // Discarded energy: 1/2 (e v_cut)^2 (m = 1, G = 1).
  BOOST_TEST(acc.discarded_energy == 0.5 * std::pow(e * acc.gamma_minus, 2),
             boost::test_tools::tolerance(1e-9));
  // Then persistent contact for good: a Close at the cut, no Open, the mass at rest on the stop.
  const auto closes = eventsOf(r.log, EventKind::Close);
  BOOST_REQUIRE_EQUAL(closes.size(), 1u);
  BOOST_TEST(closes.front().t == acc.t_cut);
  BOOST_TEST(eventsOf(r.log, EventKind::Open).empty());
  BOOST_TEST(std::abs(r.final_state.q_m(0)) < 1e-12);
  BOOST_TEST(std::abs(r.final_state.u_m(0)) < 1e-12);
}

BOOST_AUTO_TEST_CASE(damped_forced_free_flight_matches_the_matrix_exponential) {
  // Double-mass dynamics with the stops far away: x' = A x + B f(t), solved in closed form
  // with x(t) = e^{At} (x0 - xp(0)) + xp(t), xp the harmonic steady state.
  core::SystemDescription d = core::doubleMassExample();
  d.g_r = Eigen::Vector2d(100.0, 100.0);
  const core::LinearLagrangianSystem sys(d);
  std::vector<core::Sample> samples;
  core::RunHooks hooks;
  hooks.on_sample = [&](const core::Sample& s) { samples.push_back(s); };
  core::SimulationOptions opt;
  opt.dt_output = 0.5;
  const auto r = core::simulateMaster(sys, *d.master, 20.0, opt, hooks);
  BOOST_TEST(r.log.empty());

  const int f = 2;
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(2 * f, 2 * f);
  const Eigen::MatrixXd Minv = d.M.inverse();  // 2x2 diagonal reference, not the code under test
  A.topRightCorner(f, f).setIdentity();
  A.bottomLeftCorner(f, f) = -Minv * d.K;
  A.bottomRightCorner(f, f) = -Minv * d.C;
  const auto& h = d.forcing.terms().front();
  Eigen::VectorXcd b = Eigen::VectorXcd::Zero(2 * f);
  b.tail(f) = (Minv * h.amplitude).cast<std::complex<double>>();
  const std::complex<double> iw(0.0, h.omega);
  const Eigen::VectorXcd X =
      (iw * Eigen::MatrixXcd::Identity(2 * f, 2 * f) - A.cast<std::complex<double>>())
          .partialPivLu()
          .solve(b);
  auto xp = [&](double t) -> Eigen::VectorXd { return (X * std::exp(iw * t)).real(); };
  Eigen::VectorXd x0(2 * f);
  x0 << d.master->q0, d.master->u0;
  for (const auto& s : samples) {
    const Eigen::VectorXd exact = (A * s.t).exp() * (x0 - xp(0.0)) + xp(s.t);
    BOOST_TEST((s.q_m - exact.head(f)).cwiseAbs().maxCoeff() < 1e-8);
    BOOST_TEST((s.u_m - exact.tail(f)).cwiseAbs().maxCoeff() < 1e-8);
  }
}

BOOST_AUTO_TEST_CASE(first_impacts_of_a_forced_oscillator_are_roots_of_the_flight_solution) {
  const double k = 1.0, c = 0.1, F0 = 0.8, w = 1.3, g_r = 0.4, e = 0.7;
  core::HarmonicSignal force(1, {core::Harmonic{Eigen::VectorXd::Constant(1, F0), w, 0.0}});
  const core::LinearLagrangianSystem sys(oneDof(k, c, force, g_r, e, 0.2, 0.0));
  const auto r = core::simulateMaster(sys, *sys.description().master, 30.0);
  const auto impacts = eventsOf(r.log, EventKind::Impact);
  BOOST_REQUIRE_GE(impacts.size(), 3u);
  ForcedFlight fl{k, c, F0, w, 0.0, 0.2, 0.0};
  for (int n = 0; n < 3; ++n) {
    const double t_hit = firstRoot(fl, g_r, fl.t0, 30.0);
    const double v_hit = fl.v(t_hit);
    BOOST_TEST(impacts[static_cast<std::size_t>(n)].t == t_hit, boost::test_tools::tolerance(1e-8));
    BOOST_TEST(impacts[static_cast<std::size_t>(n)].gamma_minus == v_hit,
               boost::test_tools::tolerance(1e-6));
    fl = ForcedFlight{k, c, F0, w, t_hit, -g_r, -e * v_hit};  // restart from the closed form
  }
}

BOOST_AUTO_TEST_CASE(energy_balance_over_a_run_with_impacts) {
  // E(T) - E(0) = int f u dt - int c u^2 dt - sum of impact losses (T- - T+ by the law's own
  // constraint-space energies), with E = 1/2 m u^2 + 1/2 k q^2; the integrals by the trapezoidal
  // rule on a fine grid, split at every event.
  const double k = 1.0, c = 0.1, F0 = 0.8, w = 1.3, g_r = 0.4, e = 0.7;
  core::HarmonicSignal force(1, {core::Harmonic{Eigen::VectorXd::Constant(1, F0), w, 0.0}});
  const core::LinearLagrangianSystem sys(oneDof(k, c, force, g_r, e, 0.2, 0.0));
  core::SimulationOptions opt;
  opt.dt_output = 2e-4;
  double work = 0.0, dissipated = 0.0;
  bool have_prev = false;
  core::Sample prev;
  auto power = [&](const core::Sample& s) { return F0 * std::cos(w * s.t) * s.u_m(0); };
  auto loss = [&](const core::Sample& s) { return c * s.u_m(0) * s.u_m(0); };
  core::RunHooks hooks;
  hooks.on_sample = [&](const core::Sample& s) {
    if (have_prev && s.kind != core::SampleKind::AfterEvent) {
      const double dt = s.t - prev.t;
      work += 0.5 * dt * (power(prev) + power(s));
      dissipated += 0.5 * dt * (loss(prev) + loss(s));
    }
    prev = s;
    have_prev = true;
  };
  const double T = 40.0;
  const auto r = core::simulateMaster(sys, *sys.description().master, T, opt, hooks);
  double impact_loss = 0.0;
  for (const auto& ev : eventsOf(r.log, EventKind::Impact)) {
    impact_loss += laws::constraintKineticEnergy(sys.delassusFactor(),
                                                 Eigen::VectorXd::Constant(1, ev.gamma_minus)) -
                   laws::constraintKineticEnergy(sys.delassusFactor(),
                                                 Eigen::VectorXd::Constant(1, ev.gamma_plus));
  }
  BOOST_REQUIRE_GE(eventsOf(r.log, EventKind::Impact).size(), 5u);
  auto energy = [&](double q, double u) { return 0.5 * u * u + 0.5 * k * q * q; };
  const double E0 = energy(0.2, 0.0);
  const double E1 = energy(r.final_state.q_m(0), r.final_state.u_m(0));
  const double balance = E1 - E0 - (work - dissipated - impact_loss);
  BOOST_TEST(std::abs(balance) < 1e-6 * (E0 + work));
  BOOST_TEST(impact_loss > 0.0);
}

BOOST_AUTO_TEST_CASE(event_times_do_not_depend_on_the_output_grid_and_converge) {
  const core::LinearLagrangianSystem sys(core::doubleMassExample());
  auto impactTimes = [&](double rtol, double dt) {
    core::SimulationOptions opt;
    opt.integrator.rtol = rtol;
    opt.integrator.atol = rtol * 1e-2;
    opt.dt_output = dt;
    std::vector<double> t;
    const auto run = core::simulateMaster(sys, *sys.description().master, 15.0, opt);
    for (const auto& e : run.log.events()) {
      if (e.kind == EventKind::Impact) t.push_back(e.t);
    }
    return t;
  };
  const auto a = impactTimes(1e-10, 0.01);
  const auto b = impactTimes(1e-10, 0.0137);
  BOOST_REQUIRE_EQUAL(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) BOOST_TEST(std::abs(a[i] - b[i]) < 1e-8);
  const auto coarse = impactTimes(1e-7, 0.01);
  const auto fine = impactTimes(1e-12, 0.01);
  BOOST_REQUIRE_GE(std::min({coarse.size(), fine.size(), a.size()}), 10u);
  double err_coarse = 0.0, err_mid = 0.0;
  for (std::size_t i = 0; i < 10; ++i) {
    err_coarse = std::max(err_coarse, std::abs(coarse[i] - fine[i]));
    err_mid = std::max(err_mid, std::abs(a[i] - fine[i]));
  }
  BOOST_TEST_MESSAGE("event-time error vs rtol 1e-12: rtol 1e-7 " << err_coarse << ", rtol 1e-10 "
                                                                  << err_mid);
  BOOST_TEST(err_mid < 0.01 * err_coarse);  // 1000x tighter rtol: the event times follow
}

BOOST_AUTO_TEST_CASE(a_gap_dipping_below_zero_within_one_step_is_not_missed) {
  // Free undamped oscillation q = A cos t of a mass whose stop sits delta below the lowest point:
  // g = q + A - delta dips to -delta for ~2 sqrt(2 delta / A) = 3e-3 s around t = pi, far
  // shorter than the CVODE steps taken here (max_step 1): both sign changes of g fall into one
  // step, CVODE's sign test cannot see them, and the guard root must. The crossing time is
  // t_c = pi - acos((A - delta) / A).
  const double A = 1.0, delta = 1e-6;
  const core::LinearLagrangianSystem sys(
      oneDof(1.0, 0.0, core::HarmonicSignal(1), A - delta, 0.5, A, 0.0));
  core::SimulationOptions opt;
  opt.integrator.rtol = 1e-8;
  opt.integrator.atol = 1e-10;
  opt.integrator.max_step = 1.0;
  opt.dt_output = 10.0;
  const double t_c = std::numbers::pi - std::acos((A - delta) / A);
  opt.grazing_guard = false;  // the classic miss: no impact at all, the mass passes the stop
  const auto missed = core::simulateMaster(sys, *sys.description().master, 4.0, opt);
  BOOST_TEST(eventsOf(missed.log, EventKind::Impact).empty());
  opt.grazing_guard = true;
  const auto r = core::simulateMaster(sys, *sys.description().master, 4.0, opt);
  const auto impacts = eventsOf(r.log, EventKind::Impact);
  BOOST_REQUIRE_GE(impacts.size(), 1u);
  BOOST_TEST(std::abs(impacts.front().t - t_c) < 1e-4);
  BOOST_TEST(impacts.front().gamma_minus < 0.0);
}

BOOST_AUTO_TEST_CASE(double_mass_through_its_first_accumulation_and_out_of_persistent_contact) {
  const core::LinearLagrangianSystem sys(core::doubleMassExample());
  const auto& d = sys.description();
  // Contact force of contact 0 while closed, from the sampled state (independent of the engine's
  // bookkeeping): lambda = -(G_00)^-1 (W^T M^-1 (f - C u - K q))_0 for the stuck set {0}.
  double min_lambda_closed = std::numeric_limits<double>::infinity();
  double max_gap_closed = 0.0;
  bool closed = false;
  double t_close = -1.0, t_open = -1.0;
  core::RunHooks hooks;
  std::vector<core::Sample> near_open;
  auto lambda0 = [&](const core::Sample& s) {
    const Eigen::VectorXd a0 =
        sys.massFactor().solve(d.forcing.value(s.t) - d.C * s.u_m - d.K * s.q_m);
    return -(sys.W().col(0).dot(a0)) / sys.delassus()(0, 0);
  };
  auto hits = std::make_shared<core::EventLog>(2);
  hooks.on_sample = [&](const core::Sample& s) {
    if (closed && s.kind == core::SampleKind::Grid) {
      min_lambda_closed = std::min(min_lambda_closed, lambda0(s));
      max_gap_closed = std::max(max_gap_closed, std::abs(sys.gap(s.q_m, s.t)(0)));
    }
    if (s.kind == core::SampleKind::BeforeEvent) near_open.push_back(s);
  };
  // The engine's log tells when the closed interval starts; a first run finds it, a second one
  // (deterministic) checks the samples inside it.
  const auto r = core::simulateMaster(sys, *d.master, 30.0);
  for (const auto& e : r.log.events()) {
    if (e.contact == 0 && e.kind == EventKind::Close && t_close < 0) t_close = e.t;
    if (e.contact == 0 && e.kind == EventKind::Open && t_open < 0 && t_close > 0) t_open = e.t;
  }
  BOOST_REQUIRE_GE(r.accumulations.size(), 1u);
  const auto& acc = r.accumulations.front();
  BOOST_TEST(acc.contact == 0);
  BOOST_TEST(acc.t_cut > 18.0);
  BOOST_TEST(acc.t_cut < 19.3);  // where Siconos 4.4's event-driven run stops
  BOOST_TEST(acc.impacts >= 20);
  BOOST_TEST(t_close == acc.t_cut);
  BOOST_REQUIRE(t_open > t_close);
  BOOST_TEST(t_open < 30.0);
  hooks.on_sample = [&, inner = hooks.on_sample](const core::Sample& s) {
    closed = s.t > t_close && s.t < t_open;
    inner(s);
  };
  near_open.clear();
  (void)core::simulateMaster(sys, *d.master, 30.0, {}, hooks);
  BOOST_TEST(max_gap_closed < 1e-9);    // the closed contact stays at g = 0
  BOOST_TEST(min_lambda_closed > 0.0);  // with a compressive force throughout ...
  const auto it = std::find_if(near_open.begin(), near_open.end(),
                               [&](const core::Sample& s) { return s.t == t_open; });
  BOOST_REQUIRE(it != near_open.end());
  BOOST_TEST(std::abs(lambda0(*it)) < 1e-8);  // ... that reaches zero where the contact opens
  // A tighter run agrees after the accumulation and the persistent phase (t = 25 s).
  core::SimulationOptions tight;
  tight.integrator.rtol = 1e-12;
  tight.integrator.atol = 1e-14;
  core::Sample at25_default, at25_tight;
  core::RunHooks grab;
  grab.on_sample = [&](const core::Sample& s) {
    if (s.kind == core::SampleKind::Grid && std::abs(s.t - 25.0) < 1e-9) at25_default = s;
  };
  (void)core::simulateMaster(sys, *d.master, 25.0, {}, grab);
  grab.on_sample = [&](const core::Sample& s) {
    if (s.kind == core::SampleKind::Grid && std::abs(s.t - 25.0) < 1e-9) at25_tight = s;
  };
  (void)core::simulateMaster(sys, *d.master, 25.0, tight, grab);
  BOOST_TEST((at25_default.q_m - at25_tight.q_m).cwiseAbs().maxCoeff() < 1e-6);
}

BOOST_AUTO_TEST_CASE(double_mass_runs_to_1000_s_and_the_event_cap_names_the_time) {
  const core::LinearLagrangianSystem sys(core::doubleMassExample());
  core::SimulationOptions opt;
  opt.dt_output = 1.0;
  const auto r = core::simulateMaster(sys, *sys.description().master, 1000.0, opt);
  BOOST_TEST(r.final_state.t == 1000.0);
  BOOST_TEST(r.accumulations.size() >= 2u);
  BOOST_TEST(r.max_position_projection < 1e-8);
  opt.max_events_per_second = 5;
  try {
    (void)core::simulateMaster(sys, *sys.description().master, 100.0, opt);
    BOOST_FAIL("the event cap was not hit");
  } catch (const core::SimulationError& e) {
    BOOST_TEST(std::string(e.what()).find("before t = ") != std::string::npos);
  }
}

BOOST_AUTO_TEST_CASE(a_rebound_below_the_gap_tolerance_ends_the_sequence) {
  // The tutorial's 3-DOF chain (docs/tutorial.md) with restitution (0.95, 0.05): at t = 5.842 an
  // impact on contact 1 with gamma- = -3.5e-5 (above the Zeno threshold) leaves gamma+ = 1.75e-6
  // against a constraint acceleration of -1.23: a flight of 2.9 us with an apex of 1.2e-12 m,
  // the size of the root offset. CVODE's interpolant then put g_1 below zero with gamma_1 > 0,
  // the contact's root never fired again and the run stopped at t = 7.15 ("penetration ...
  // began before the last step"). Such a rebound (apex <= gap_tolerance) now ends the sequence.
  // Independent check: CVODE and the exact flow run through the same events to the same state.
  core::SystemDescription d;
  d.name = "three-dof-chain";
  d.M = Eigen::Matrix3d::Identity();
  d.C = 0.1 * Eigen::Matrix3d::Identity();
  d.K.resize(3, 3);
  d.K << 2, -1, 0, -1, 2, -1, 0, -1, 1;
  d.W.resize(3, 2);
  d.W << 0, 0, 1, -1, 0, 1;
  d.g_r = Eigen::Vector2d(0.5, 0.3);
  d.forcing = core::HarmonicSignal(3, {core::Harmonic{Eigen::Vector3d(1.5, 0.0, 0.0), 1.2, 0.0}});
  d.gap_offset = core::HarmonicSignal(2);
  d.impact_law = {laws::ImpactLawKind::Poisson, Eigen::Vector2d(0.95, 0.05)};
  d.master = core::InitialState{Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()};
  const core::LinearLagrangianSystem sys(d);
  core::SimulationOptions exact;
  exact.integrator.kind = core::IntegratorKind::Exact;
  const auto a = core::simulateMaster(sys, *d.master, 30.0, core::SimulationOptions{});
  const auto b = core::simulateMaster(sys, *d.master, 30.0, exact);
  BOOST_TEST(a.log.size() == b.log.size());
  BOOST_TEST(a.accumulations.size() == b.accumulations.size());
  BOOST_TEST(!a.accumulations.empty());
  BOOST_TEST(a.final_state.q_m.isApprox(b.final_state.q_m, 1e-6));
  BOOST_TEST(a.final_state.u_m.isApprox(b.final_state.u_m, 1e-6));
}
