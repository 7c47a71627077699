#define BOOST_TEST_MODULE core.exact_integrator
#include <boost/test/unit_test.hpp>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <complex>
#include <iomanip>
#include <numbers>
#include <tuple>
#include <unsupported/Eigen/MatrixFunctions>
#include <vector>

#include "impactkit/core/engine/master_simulation.hpp"
#include "impactkit/core/engine/slave_simulation.hpp"
#include "impactkit/core/examples/examples.hpp"
#include "impactkit/core/integrators/exact_integrator.hpp"

using namespace impactkit;

namespace {

std::vector<double> impactTimes(const core::EventLog& log, double before) {
  std::vector<double> t;
  for (const auto& e : log.events()) {
    if (e.kind == core::EventKind::Impact && e.t < before) t.push_back(e.t);
  }
  return t;
}

core::SimulationOptions exactOptions() {
  core::SimulationOptions o;
  o.integrator.kind = core::IntegratorKind::Exact;
  return o;
}

}  // namespace

BOOST_AUTO_TEST_CASE(single_mass_on_a_stop_matches_the_closed_form) {
  // x'' + x = 0, stop at g = x + 1 >= 0, Newton e = 0.8, x(0) = 0, u(0) = -2: x = -2 sin t hits
  // x = -1 at t1 = pi/6 with gamma- = -sqrt(3). A flight from x = -1 with u+ = a > 0 is
  // x = -cos s + a sin s, back at -1 after s = 2 pi - 2 atan(a) with speed a (energy): the
  // impact speeds are e^k sqrt(3), the flight times 2 pi - 2 atan(e^k sqrt(3)).
  core::SystemDescription s;
  s.name = "one-dof";
  s.M = Eigen::MatrixXd::Identity(1, 1);
  s.C = Eigen::MatrixXd::Zero(1, 1);
  s.K = Eigen::MatrixXd::Identity(1, 1);
  s.W = Eigen::MatrixXd::Identity(1, 1);
  s.g_r = Eigen::VectorXd::Constant(1, 1.0);
  s.forcing = core::HarmonicSignal(1);
  s.gap_offset = core::HarmonicSignal(1);
  const double e = 0.8;
  s.impact_law = {laws::ImpactLawKind::Newton, Eigen::VectorXd::Constant(1, e)};
  s.allow_undamped = true;
  const core::LinearLagrangianSystem sys(s);
  const core::InitialState x0{Eigen::VectorXd::Zero(1), Eigen::VectorXd::Constant(1, -2.0)};
  const auto r = core::simulateMaster(sys, x0, 40.0, exactOptions());
  const auto t = impactTimes(r.log, 40.0);
  BOOST_TEST_REQUIRE(t.size() >= 6u);
  double t_ref = std::numbers::pi / 6.0;
  double speed = std::sqrt(3.0);
  for (std::size_t k = 0; k < 6; ++k) {
    BOOST_TEST(std::abs(t[k] - t_ref) < 1e-12, "impact " << k << ": " << t[k] << " vs " << t_ref);
    speed *= e;
    t_ref += 2.0 * std::numbers::pi - 2.0 * std::atan(speed);
  }
}

BOOST_AUTO_TEST_CASE(double_mass_impact_times_agree_with_tight_cvode) {
  // The double-mass master is chaotic: differences grow by about 10x per few impacts, so the
  // comparison with CVODE at its tightest useful tolerance is done on the first impacts, and the
  // exact integrator is compared with itself at a 10x smaller sampling step (a different
  // sequence of matrix exponentials, Taylor expansions and root brackets) on all 25 impacts
  // before t = 18 s.
  const core::LinearLagrangianSystem sys(core::doubleMassExample());
  const auto& d = sys.description();
  core::SimulationOptions cv;
  cv.integrator.rtol = 1e-13;
  cv.integrator.atol = 1e-16;
  const auto t_cvode = impactTimes(core::simulateMaster(sys, *d.master, 18.0, cv).log, 18.0);
  const auto t_exact =
      impactTimes(core::simulateMaster(sys, *d.master, 18.0, exactOptions()).log, 18.0);
  core::SimulationOptions fine = exactOptions();
  fine.integrator.max_step = 0.01;
  const auto t_fine = impactTimes(core::simulateMaster(sys, *d.master, 18.0, fine).log, 18.0);
  BOOST_TEST_REQUIRE(t_exact.size() == 25u);
  BOOST_TEST_REQUIRE(t_cvode.size() == t_exact.size());
  BOOST_TEST_REQUIRE(t_fine.size() == t_exact.size());
  // Before the slow impacts that approach the accumulation near t = 18 s (impacts 18-25 have
  // |gamma-| ~ 1e-2, so a gap difference shows up 100x larger in time), both exact runs agree to
  // 1e-10; after it the chaos has amplified their ~1e-13 round-off differences at the first
  // impact to about 2e-9 (measured), so 1e-8 there.
  auto worst = [](const std::vector<double>& a, const std::vector<double>& b, std::size_t n) {
    double w = 0.0;
    for (std::size_t k = 0; k < n; ++k) w = std::max(w, std::abs(a[k] - b[k]));
    return w;
  };
  const double cvode10 = worst(t_cvode, t_exact, 10);
  const double fine17 = worst(t_fine, t_exact, 17);
  const double fine25 = worst(t_fine, t_exact, 25);
  BOOST_TEST_MESSAGE("vs CVODE 1e-13, first 10 impacts: " << cvode10 << "; vs h/10, first 17: "
                                                          << fine17 << ", all 25: " << fine25);
  BOOST_TEST(cvode10 < 1e-9);  // CVODE's own error dominates (measured 2.6e-10)
  BOOST_TEST(fine17 < 1e-10);
  BOOST_TEST(fine25 < 1e-8);
}

BOOST_AUTO_TEST_CASE(double_mass_observer_V_never_increases) {
  const core::LinearLagrangianSystem sys(core::doubleMassExample());
  const auto& d = sys.description();
  double V0 = -1.0, V_prev = 0.0, V_end = 0.0, max_increase = 0.0;
  core::RunHooks hooks;
  hooks.on_sample = [&](const core::Sample& s) {
    const double V = sys.incrementalEnergy(s.e, s.v);
    if (V0 < 0.0) V0 = V_prev = V;
    max_increase = std::max(max_increase, V - V_prev);
    V_prev = V_end = V;
  };
  const auto r = core::simulateObserver(sys, *d.master, *d.slave, 200.0, exactOptions(), {}, hooks);
  BOOST_TEST_MESSAGE("exact observer: V0 " << V0 << ", V(200) " << V_end << ", max increase "
                                           << max_increase << ", events " << r.log.size());
  BOOST_TEST(r.log.size() > 50u);
  BOOST_TEST(max_increase <= 1e-12 * V0);
  BOOST_TEST(V_end < 1e-6 * V0);
}

BOOST_AUTO_TEST_CASE(double_mass_observer_V_agrees_with_cvode_up_to_t_10) {
  // Both integrators on the same grid (dt_output = 0.01): V(t) of the observer for t <= 10, the
  // horizon over which the chaotic master is still reproducible.
  const core::LinearLagrangianSystem sys(core::doubleMassExample());
  const auto& d = sys.description();
  auto trace = [&](const core::SimulationOptions& o) {
    std::vector<double> V;
    core::RunHooks hooks;
    hooks.on_sample = [&](const core::Sample& s) {
      if (s.kind == core::SampleKind::Grid) V.push_back(sys.incrementalEnergy(s.e, s.v));
    };
    (void)core::simulateObserver(sys, *d.master, *d.slave, 10.0, o, {}, hooks);
    return V;
  };
  core::SimulationOptions cv;
  cv.integrator.rtol = 1e-12;
  cv.integrator.atol = 1e-14;
  const auto V_cvode = trace(cv);
  const auto V_exact = trace(exactOptions());
  BOOST_TEST_REQUIRE(V_cvode.size() == V_exact.size());
  double worst = 0.0;
  for (std::size_t k = 0; k < V_exact.size(); ++k)
    worst = std::max(worst, std::abs(V_cvode[k] - V_exact[k]));
  BOOST_TEST_MESSAGE("observer V(t <= 10), exact vs CVODE 1e-12: " << worst << " (V0 "
                                                                   << V_exact.front() << ")");
  BOOST_TEST(worst < 1e-8 * V_exact.front());
}

BOOST_AUTO_TEST_CASE(beam_observer_passes_t_25_and_agrees_with_cvode) {
  // Regression: a Newton variant of the root polishing returned the same root at the start of
  // the interval forever after t = 25.05 s on this run (no progress). The observer over 30 s
  // must finish with the same event count as CVODE at tight tolerance and the same final V.
  const core::LinearLagrangianSystem sys(core::beamExample());
  const auto& d = sys.description();
  auto run = [&](const core::SimulationOptions& o) {
    double V_end = 0.0;
    core::RunHooks hooks;
    hooks.on_sample = [&](const core::Sample& s) { V_end = sys.incrementalEnergy(s.e, s.v); };
    const auto r = core::simulateObserver(sys, *d.master, *d.slave, 30.0, o, {}, hooks);
    return std::pair{r.log.size(), V_end};
  };
  // V(30) follows the master, whose state at 30 s differs between CVODE at 1e-12 and the exact
  // flow by ~1e-4 (measured): V(30) of CVODE, relative to the exact flow's, is 6.8e-7, 1.3e-6,
  // -6.2e-7, 1.5e-7 at rtol 1e-11, 1e-12, 1e-13, 3e-14 (the master alone, as simulateMaster
  // runs it). The joint run of earlier versions (the error state in the master's step control)
  // gave 6e-8 at 1e-12 by the accident of a tighter master; rtol 1e-13 here.
  core::SimulationOptions cv;
  cv.integrator.rtol = 1e-13;
  cv.integrator.atol = 1e-15;
  const auto [events_cvode, V_cvode] = run(cv);
  const auto [events_exact, V_exact] = run(exactOptions());
  BOOST_TEST_MESSAGE("beam observer 30 s: events exact "
                     << events_exact << ", cvode " << events_cvode << "; V_end "
                     << std::setprecision(17) << V_exact << " vs " << V_cvode);
  BOOST_TEST(events_exact == events_cvode);
  BOOST_TEST(std::abs(V_exact - V_cvode) <= 1e-6 * V_cvode);
}

BOOST_AUTO_TEST_CASE(a_dip_between_two_samples_is_found) {
  // z = (c, s, 1) with c = cos t, s = sin t; r = 1 - eps - cos t is positive at both samples
  // t = -0.3 and t = 0.3 (sampling step 0.6) and negative for |t| < acos(1 - eps).
  const double eps = 1e-3;
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(3, 3);
  A(0, 1) = -1.0;
  A(1, 0) = 1.0;
  const core::LinearMode mode = core::LinearMode::make(A, 0.6);
  BOOST_TEST(mode.sample_step == 0.6);
  Eigen::MatrixXd R(1, 3);
  R << -1.0, 0.0, 1.0 - eps;
  core::ExactIntegrator integ(2, 1);
  integ.setPhase(mode, R);
  const double t0 = -0.3;
  integ.reinit(t0, Eigen::Vector3d(std::cos(t0), std::sin(t0), 1.0));
  integ.setRootDirections({-1});
  double t = 0.0;
  Eigen::VectorXd y(2);
  const auto status = integ.advance(1.0, t, y);
  BOOST_TEST_REQUIRE((status == core::ExactIntegrator::Status::Root));
  BOOST_TEST(integ.rootsFound()[0] == -1);
  BOOST_TEST(std::abs(t + std::acos(1.0 - eps)) < 1e-14);
  BOOST_TEST(std::abs(y(0) - std::cos(t)) < 1e-15);
  // Only decreasing crossings were asked for: the way back up is not a root.
  BOOST_TEST((integ.advance(1.0, t, y) == core::ExactIntegrator::Status::ReachedOutput));
  BOOST_TEST(std::abs(y(0) - std::cos(1.0)) < 1e-14);
}

namespace {

// An independent reference for the double-mass master's impact sequence: the free flight in
// closed form in long double (64-bit mantissa, 2^11 times finer than double), through Eigen's
// matrix exponential of A s evaluated afresh at every time asked (no Taylor series, no cached
// transition chain), impacts located by plain bisection on g_i, and the impact law in the form it
// takes for this system (W = I, M diagonal: G is diagonal, each impact touches one contact, and
// the Poisson law is gamma+ = -e gamma-). Valid while no contact persists (before the first
// accumulation); asserts that nothing else happened.
using Ld = long double;
using MatL = Eigen::Matrix<Ld, Eigen::Dynamic, Eigen::Dynamic>;
using VecL = Eigen::Matrix<Ld, Eigen::Dynamic, 1>;

std::vector<double> longDoubleImpactTimes(const core::SystemDescription& d, int count) {
  const int f = static_cast<int>(d.M.rows());
  BOOST_REQUIRE(d.W.isApprox(Eigen::MatrixXd::Identity(f, f)));
  BOOST_REQUIRE(d.M.isDiagonal());
  BOOST_REQUIRE_EQUAL(d.forcing.terms().size(), 1u);
  BOOST_REQUIRE(d.gap_offset.isZero());
  const auto& h = d.forcing.terms().front();
  // x = (q, u): x' = A x + Re(B e^{i(omega t + phase)}), B = (0, M^-1 a).
  MatL A = MatL::Zero(2 * f, 2 * f);
  const MatL Minv = d.M.cast<Ld>().inverse();  // diagonal: exact up to one rounding per entry
  A.topRightCorner(f, f).setIdentity();
  A.bottomLeftCorner(f, f) = -Minv * d.K.cast<Ld>();
  A.bottomRightCorner(f, f) = -Minv * d.C.cast<Ld>();
  using Cl = std::complex<Ld>;
  Eigen::Matrix<Cl, Eigen::Dynamic, 1> B = Eigen::Matrix<Cl, Eigen::Dynamic, 1>::Zero(2 * f);
  B.tail(f) = (Minv * h.amplitude.cast<Ld>()).cast<Cl>();
  const Ld omega = h.omega, phase = h.phase;
  // Particular solution x_p(t) = Re(X e^{i(omega t + phase)}), (i omega I - A) X = B.
  const Eigen::Matrix<Cl, Eigen::Dynamic, Eigen::Dynamic> S =
      Cl(0, omega) * Eigen::Matrix<Cl, Eigen::Dynamic, Eigen::Dynamic>::Identity(2 * f, 2 * f) -
      A.cast<Cl>();
  const Eigen::Matrix<Cl, Eigen::Dynamic, 1> X = S.partialPivLu().solve(B);
  auto particular = [&](Ld t) -> VecL { return (X * std::exp(Cl(0, omega * t + phase))).real(); };
  // x(t0 + s) = e^{A s} (x0 - x_p(t0)) + x_p(t0 + s)
  auto flow = [&](Ld t0, const VecL& x0, Ld s) -> VecL {
    const MatL E = (A * s).exp();
    return E * (x0 - particular(t0)) + particular(t0 + s);
  };
  VecL x(2 * f);
  x << d.master->q0.cast<Ld>(), d.master->u0.cast<Ld>();
  const VecL g_r = d.g_r.cast<Ld>();
  Ld t = 0;
  const Ld step = 1e-3L;  // sampling of the gaps: far below the flight times (>= 0.02 s here)
  std::vector<double> times;
  while (static_cast<int>(times.size()) < count) {
    const VecL xb = flow(t, x, step);
    int hit = -1;
    for (int i = 0; i < f; ++i) {
      if (xb(i) + g_r(i) <= 0) hit = hit < 0 ? i : hit;
    }
    if (hit < 0) {
      t += step;
      x = xb;
      continue;
    }
    // Bisection of the first gap to reach zero within (t, t + step].
    Ld lo = 0, up = step;
    for (int it = 0; it < 80; ++it) {
      const Ld mid = (lo + up) / 2;
      const VecL xm = flow(t, x, mid);
      bool any = false;
      for (int i = 0; i < f; ++i) any = any || xm(i) + g_r(i) <= 0;
      (any ? up : lo) = mid;
    }
    x = flow(t, x, up);
    t += up;
    int contact = -1;
    for (int i = 0; i < f; ++i) {
      if (x(i) + g_r(i) <= 0) {
        BOOST_REQUIRE_MESSAGE(contact < 0,
                              "two contacts at once at t = " << static_cast<double>(t));
        contact = i;
      }
    }
    BOOST_REQUIRE(contact >= 0);
    BOOST_REQUIRE_MESSAGE(x(f + contact) < 0, "a grazing impact at t = " << static_cast<double>(t));
    x(contact) = -g_r(contact);  // projected onto g_i = 0, as the engine does
    x(f + contact) *= -static_cast<Ld>(d.impact_law.restitution(contact));
    times.push_back(static_cast<double>(t));
  }
  return times;
}

}  // namespace

BOOST_AUTO_TEST_CASE(double_mass_first_25_impacts_match_a_long_double_reference) {
  // The target: the exact integrator reproduces the master's first 25 impact times
  // (up to the first accumulation near t = 18 s) to 1e-10. The reference above shares no code
  // with the integrator (long double, Eigen's expm, bisection on the gaps themselves).
  const auto d = core::doubleMassExample();
  const core::LinearLagrangianSystem sys(d);
  const auto run = core::simulateMaster(sys, *d.master, 18.05, exactOptions());
  std::vector<double> exact;
  for (const auto& e : run.log.events()) {
    BOOST_REQUIRE_MESSAGE(e.kind == core::EventKind::Impact || exact.size() >= 25,
                          "a non-impact event among the first 25 at t = " << e.t);
    if (e.kind == core::EventKind::Impact && exact.size() < 25) exact.push_back(e.t);
  }
  BOOST_REQUIRE_EQUAL(exact.size(), 25u);
  const std::vector<double> reference = longDoubleImpactTimes(d, 25);
  double worst = 0.0;
  for (std::size_t k = 0; k < 25; ++k) worst = std::max(worst, std::abs(exact[k] - reference[k]));
  BOOST_TEST_MESSAGE("first 25 impacts, exact vs long-double reference: " << worst << " s");
  BOOST_TEST(worst < 1e-10);
}

BOOST_AUTO_TEST_CASE(slave_replaying_a_log_agrees_with_cvode_between_events) {
  // A slave-only run (driven by a master's log, as in every Monte-Carlo trial) from a state far
  // from the master's: with no event before t = 3.117, the slave's flow up to there is smooth, and
  // the exact flow and CVODE must agree on every grid sample. (A slave that followed a wrong
  // branch of the closed form jumped by 0.4 in q_s1 at t = 2.88 in a Monte-Carlo study.)
  const auto d = core::doubleMassExample();
  const core::LinearLagrangianSystem sys(d);
  const auto master = core::simulateMaster(sys, *d.master, 20.0, exactOptions());
  const core::InitialState slave{Eigen::Vector2d(1.0373083999320927, 1.540162312816274),
                                 Eigen::Vector2d(2.306492612513728, 0.5951052708894147)};
  auto gridStates = [&](const core::SimulationOptions& o) {
    std::vector<Eigen::VectorXd> x;
    core::RunHooks hooks;
    hooks.on_sample = [&](const core::Sample& s) {
      if (s.kind != core::SampleKind::Grid) return;
      Eigen::VectorXd z(4);
      z << s.q_s, s.u_s;
      x.push_back(z);
    };
    (void)core::simulateSlave(sys, master.log, slave, 20.0, o, {}, hooks);
    return x;
  };
  core::SimulationOptions tight;
  tight.integrator.rtol = 1e-12;
  tight.integrator.atol = 1e-14;
  const auto exact = gridStates(exactOptions());
  const auto cvode = gridStates(tight);
  BOOST_REQUIRE_EQUAL(exact.size(), cvode.size());
  double worst = 0.0;
  std::size_t at = 0;
  for (std::size_t k = 0; k < exact.size(); ++k) {
    const double d_k = (exact[k] - cvode[k]).cwiseAbs().maxCoeff();
    if (d_k > worst) {
      worst = d_k;
      at = k;
    }
  }
  BOOST_TEST_MESSAGE("slave replay, exact vs CVODE 1e-12 over 20 s: " << worst << " at grid index "
                                                                      << at);
  BOOST_TEST(worst < 1e-6);
}

BOOST_AUTO_TEST_CASE(sparse_products_agree_with_the_dense_ones) {
  // A decoupled generator (30 damped oscillators of increasing frequency, each forced by one
  // harmonic, and the constant state: N = 63 >= kSparseMinSize) takes the sparse products; the
  // same mode with them switched off runs the dense ones. Roots and states agree to round-off.
  const int f = 30, N = 2 * f + 3;
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(N, N);
  for (int i = 0; i < f; ++i) {
    const double w = 1.0 + 0.7 * i;
    A(2 * i, 2 * i + 1) = 1.0;
    A(2 * i + 1, 2 * i) = -w * w;
    A(2 * i + 1, 2 * i + 1) = -0.05;
    A(2 * i + 1, 2 * f + 1) = 0.3;  // forced by c = cos(2.5 t)
  }
  A(2 * f + 1, 2 * f + 2) = -2.5;
  A(2 * f + 2, 2 * f + 1) = 2.5;
  const core::LinearMode sparse = core::LinearMode::make(A, 0.0);
  BOOST_TEST_REQUIRE(sparse.sparse);
  core::LinearMode dense = sparse;
  dense.sparse = false;
  Eigen::MatrixXd R = Eigen::MatrixXd::Zero(2, N);
  for (int i = 0; i < f; ++i) {
    R(0, 2 * i) = 1.0 / (1.0 + i);
    R(1, 2 * i + 1) = 0.1 / (1.0 + i);
  }
  R(0, 2 * f) = -0.05;
  R(1, 2 * f) = 0.02;
  Eigen::VectorXd z0 = Eigen::VectorXd::Zero(N);
  z0(0) = 0.2;
  z0(2 * f) = 1.0;
  z0(2 * f + 1) = 1.0;
  auto run = [&](const core::LinearMode& mode) {
    core::ExactIntegrator integ(2 * f, 2);
    integ.setPhase(mode, R);
    integ.reinit(0.0, z0);
    integ.setRootDirections({0, 0});
    std::vector<double> times;
    Eigen::VectorXd y(2 * f), dy(2 * f);
    double t = 0.0;
    while (t < 20.0) {
      const auto status = integ.advance(20.0, t, y);
      if (status == core::ExactIntegrator::Status::Root) times.push_back(t);
      if (status == core::ExactIntegrator::Status::ReachedOutput) break;
    }
    integ.dky(t, 1, dy);
    return std::tuple{times, y, dy};
  };
  const auto [t_s, y_s, dy_s] = run(sparse);
  const auto [t_d, y_d, dy_d] = run(dense);
  BOOST_TEST_REQUIRE(t_s.size() == t_d.size());
  BOOST_TEST(t_s.size() > 10u);
  for (std::size_t k = 0; k < t_s.size(); ++k) BOOST_TEST(std::abs(t_s[k] - t_d[k]) < 1e-12);
  BOOST_TEST((y_s - y_d).cwiseAbs().maxCoeff() < 1e-12);
  BOOST_TEST((dy_s - dy_d).cwiseAbs().maxCoeff() < 1e-10 * dy_d.cwiseAbs().maxCoeff());
}
