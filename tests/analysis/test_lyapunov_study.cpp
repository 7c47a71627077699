#define BOOST_TEST_MODULE analysis.lyapunov_study
#include <boost/test/unit_test.hpp>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "impactkit/analysis/lyapunov_study.hpp"
#include "impactkit/analysis/observer_exponent.hpp"
#include "impactkit/core/engine/master_simulation.hpp"
#include "impactkit/core/examples/examples.hpp"
#include "impactkit/laws/errors.hpp"
#include "scratch_path.hpp"

using namespace impactkit;

namespace {

analysis::LyapunovStudyOptions studyOptions(const std::filesystem::path& out, double t_end,
                                            double transient, int checkpoint_every = 0) {
  analysis::LyapunovStudyOptions o;
  o.checkpoint_every = checkpoint_every;
  o.spectrum.t_end = t_end;
  o.spectrum.transient = transient;
  o.spectrum.renormalise = 0.5;
  o.out = out;
  o.figure = false;
  o.tangent.keep_saltation_matrices = false;
  return o;
}

/// |(q, u)|_E.
double energyNorm(const core::LinearLagrangianSystem& s, const Eigen::VectorXd& x) {
  const int f = s.dofs();
  return std::sqrt(2.0 * s.incrementalEnergy(x.head(f), x.tail(f)));
}

struct TwoTrajectoryEstimate {
  double exponent = 0.0, uncertainty = 0.0;
};

/// The largest exponent by Benettin's two-trajectory method through the plain simulator
/// (core::simulateMaster, no tangent): a reference and a neighbour at distance delta, restarted
/// every `interval` seconds at a grid instant with every contact open (the engine starts at t = 0,
/// so each segment runs on the system shifted in time, analysis::shiftedInTime); the neighbour is
/// put back at distance delta along the separation, log(separation / delta) summed.
TwoTrajectoryEstimate twoTrajectory(const core::SystemDescription& d, double t_end,
                                    double transient, double interval, double delta_rel,
                                    int windows) {
  const core::LinearLagrangianSystem system(d);
  const int f = system.dofs();
  core::SimulationOptions so;
  so.integrator.kind = core::IntegratorKind::Exact;
  Eigen::VectorXd x(2 * f);
  x << d.master->q0, d.master->u0;
  Eigen::VectorXd dir = Eigen::VectorXd::LinSpaced(2 * f, 1.0, 2.0);
  dir /= energyNorm(system, dir);
  const double delta = delta_rel * energyNorm(system, x);
  std::vector<double> wsum(static_cast<std::size_t>(windows), 0.0),
      wlen(static_cast<std::size_t>(windows), 0.0);
  double t = 0.0;
  auto runFrom = [&](const Eigen::VectorXd& x0, double a, double dt, bool& free_at_end) {
    core::SystemDescription s = analysis::shiftedInTime(d, a);
    s.master.reset();
    s.slave.reset();
    const core::LinearLagrangianSystem shifted(s);
    so.dt_output = dt;
    const auto r = core::simulateMaster(shifted, {x0.head(f), x0.tail(f)}, dt, so);
    free_at_end = true;
    for (int i = 0; i < shifted.contacts(); ++i)
      free_at_end = free_at_end && !r.log.closedAfter(i, dt);
    Eigen::VectorXd out(2 * f);
    out << r.final_state.q_m, r.final_state.u_m;
    return out;
  };
  while (t < t_end - 1e-9) {
    // Extend the segment over closed phases of the reference (restarts in free flight only).
    double dt = std::min(interval, t_end - t);
    Eigen::VectorXd xr, xp;
    for (;;) {
      bool free_r = true, free_p = true;
      xr = runFrom(x, t, dt, free_r);
      xp = runFrom(x + delta * dir, t, dt, free_p);
      if ((free_r && free_p) || t + dt >= t_end - 1e-9) break;
      dt = std::min(dt + interval, t_end - t);
    }
    const Eigen::VectorXd sep = xp - xr;
    const double g = energyNorm(system, sep) / delta;
    dir = sep / energyNorm(system, sep);
    if (t >= transient - 1e-9) {
      const int w =
          std::min(windows - 1, static_cast<int>((t - transient) / (t_end - transient) * windows));
      wsum[static_cast<std::size_t>(w)] += std::log(g);
      wlen[static_cast<std::size_t>(w)] += dt;
    }
    x = xr;
    t += dt;
  }
  TwoTrajectoryEstimate e;
  double total = 0.0, len = 0.0;
  std::vector<double> est;
  for (int w = 0; w < windows; ++w) {
    total += wsum[static_cast<std::size_t>(w)];
    len += wlen[static_cast<std::size_t>(w)];
    est.push_back(wsum[static_cast<std::size_t>(w)] / wlen[static_cast<std::size_t>(w)]);
  }
  e.exponent = total / len;
  double mean = 0.0;
  for (double v : est) mean += v;
  mean /= windows;
  double var = 0.0;
  for (double v : est) var += (v - mean) * (v - mean);
  e.uncertainty = std::sqrt(var / (windows - 1) / windows);
  return e;
}

}  // namespace

// Liouville on a run without captures: the sum of the exponents equals the time average of
// tr(A) over the phases plus sum log|det S_k| / T. Computed here apart from the tangent: the
// impact oscillator's one free mode has tr(A) = -c/m throughout (no persistent contact), and a
// single-contact Newton impact without r(t) has det S = e^2 (matrix determinant lemma on (T1):
// det R_x = 1 - (1 + e) = -e, times gamma+/gamma- = -e), so the sum must be
//     -c/m + 2 log(e) N / (T - T_0),
// N the impacts of the master's event log (core::simulateMaster, not the tangent) after T_0.
BOOST_AUTO_TEST_CASE(liouville_sum_against_the_event_log) {
  const core::SystemDescription d = core::impactOscillatorExample();
  const core::LinearLagrangianSystem system(d);
  const double T0 = 10.0, T = 110.0;
  const auto out = test::scratchPath("lyapunov_study", "liouville");
  const auto r = analysis::runLyapunovStudy(system, *d.master, studyOptions(out, T, T0));
  BOOST_REQUIRE(r.complete);
  BOOST_REQUIRE_EQUAL(r.spectrum.captures, 0u);  // the claim's premise
  core::SimulationOptions so;
  so.integrator.kind = core::IntegratorKind::Exact;
  const auto master = core::simulateMaster(system, *d.master, T, so);
  long impacts = 0;
  for (const auto& e : master.log.events())
    if (e.kind == core::EventKind::Impact && e.t > T0) ++impacts;
  BOOST_REQUIRE_GT(impacts, 10);
  const double e = d.impact_law.restitution(0);
  const double trace = -(d.M.llt().solve(d.C)).trace();
  const double expected = trace + 2.0 * std::log(e) * static_cast<double>(impacts) / (T - T0);
  BOOST_TEST_MESSAGE("Liouville: sum " << r.spectrum.sum << ", from the event log " << expected
                                       << " (" << impacts << " impacts)");
  // Round-off of ~200 QR steps and of the saltation determinants: 1e-9 absolute.
  BOOST_CHECK_SMALL(r.spectrum.sum - expected, 1e-9);
  BOOST_CHECK_SMALL(r.spectrum.liouville_sum - expected, 1e-9);
  BOOST_CHECK_EQUAL(r.spectrum.summed_events, static_cast<std::size_t>(impacts));
}

// The largest exponent of Example 1 (chaotic, with captures: the lower exponents are -inf)
// against Benettin's two-trajectory estimate through the plain simulator, within 3 combined
// standard errors of the two estimates' windows.
BOOST_AUTO_TEST_CASE(largest_exponent_against_two_trajectories) {
  const core::SystemDescription d = core::doubleMassExample();
  const core::LinearLagrangianSystem system(d);
  const double T0 = 20.0, T = 320.0;
  const auto out = test::scratchPath("lyapunov_study", "benettin");
  auto o = studyOptions(out, T, T0);
  o.spectrum.exponents = 1;
  const auto r = analysis::runLyapunovStudy(system, *d.master, o);
  const auto b = twoTrajectory(d, T, T0, 1.0, 1e-7, 10);
  const double l = r.spectrum.exponents(0), u = r.spectrum.uncertainty(0);
  BOOST_TEST_MESSAGE("largest exponent: QR " << l << " +- " << u << ", two trajectories "
                                             << b.exponent << " +- " << b.uncertainty);
  BOOST_REQUIRE(std::isfinite(l));
  BOOST_CHECK_GT(l, 0.0);  // Example 1's master is chaotic
  BOOST_CHECK_SMALL(l - b.exponent, 3.0 * std::hypot(u, b.uncertainty));
}

// The run directory: summary.json's spectrum block, running.csv one line per summed interval,
// -inf written as the string "-inf", never NaN; a resume from a checkpoint of another run is
// refused naming the first differing field.
BOOST_AUTO_TEST_CASE(summary_running_and_resume_fingerprint) {
  const core::SystemDescription d = core::doubleMassExample();
  const core::LinearLagrangianSystem system(d);
  const auto out = test::scratchPath("lyapunov_study", "files");
  auto o = studyOptions(out, 80.0, 10.0, 10);
  const auto r = analysis::runLyapunovStudy(system, *d.master, o);
  std::ifstream in(out / "summary.json");
  const auto s = nlohmann::json::parse(in);
  const auto& ex = s["spectrum"]["exponents"];
  BOOST_REQUIRE_EQUAL(ex.size(), 4u);
  for (std::size_t i = 0; i < 4; ++i) {
    if (r.spectrum.killed[i]) {
      BOOST_CHECK_EQUAL(ex[i].get<std::string>(), "-inf");
    } else {
      BOOST_CHECK_EQUAL(ex[i].get<double>(), r.spectrum.exponents(static_cast<Eigen::Index>(i)));
    }
  }
  std::ifstream rc(out / "running.csv");
  std::string line;
  int lines = -1;
  while (std::getline(rc, line)) {
    ++lines;
    BOOST_CHECK(line.find("nan") == std::string::npos);
  }
  BOOST_CHECK_EQUAL(lines, 140);  // (80 - 10) / 0.5
  BOOST_CHECK(std::filesystem::exists(out / "checkpoint.json"));
  // Resume with another renormalisation interval: refused, naming it.
  auto other = o;
  other.resume = true;
  other.spectrum.renormalise = 0.25;
  try {
    (void)analysis::runLyapunovStudy(system, *d.master, other);
    BOOST_ERROR("no error");
  } catch (const laws::InputError& e) {
    BOOST_CHECK_EQUAL(e.field(), "lyapunov.resume");
    BOOST_CHECK(std::string(e.message()).find("renormalise") != std::string::npos);
  }
}

// A checkpoint deferred by a persistent contact falls on a step that is not a multiple of
// checkpoint_every; a resume from it must restart at the same steps as the uninterrupted run
// (whose count restarts at every checkpoint), or the chaotic master diverges from the reference.
// The study stops (its stop flag) at the first such checkpoint; the resume ends with the
// uninterrupted run's exponents bit for bit.
BOOST_AUTO_TEST_CASE(resume_from_a_deferred_checkpoint_is_bit_for_bit) {
  const core::SystemDescription d = core::doubleMassExample();
  const core::LinearLagrangianSystem system(d);
  const auto out = test::scratchPath("lyapunov_study", "deferred");
  const auto o = studyOptions(out, 1500.0, 0.0, 10);
  std::atomic<bool> stop{false};
  std::size_t deferred_at = 0;
  auto interrupted = o;
  interrupted.stop = &stop;
  interrupted.on_progress = [&](std::size_t, std::size_t) {
    std::ifstream in(out / "checkpoint.json");
    if (!in || stop) return;
    const auto steps = nlohmann::json::parse(in)["steps"].get<std::size_t>();
    if (steps % 10 != 0) {
      deferred_at = steps;
      stop = true;
    }
  };
  const auto first = analysis::runLyapunovStudy(system, *d.master, interrupted);
  BOOST_TEST_REQUIRE(!first.complete, "a checkpoint was deferred before t_end");
  auto resumed = o;
  resumed.resume = true;
  const auto r = analysis::runLyapunovStudy(system, *d.master, resumed);
  BOOST_TEST_REQUIRE(r.complete);
  auto uninterrupted = o;  // the same restarts (one at every checkpoint)
  uninterrupted.out = test::scratchPath("lyapunov_study", "reference");
  const auto reference = analysis::runLyapunovStudy(system, *d.master, uninterrupted);
  for (Eigen::Index i = 0; i < 4; ++i)
    BOOST_TEST(r.spectrum.exponents(i) == reference.spectrum.exponents(i),
               "exponent " << i << " after a resume at step " << deferred_at);
}
