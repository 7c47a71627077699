#define BOOST_TEST_MODULE analysis.bifurcation_diagram
#include <boost/test/unit_test.hpp>

#include <Eigen/Dense>
#include <algorithm>
#include <atomic>
#include <cmath>
#include <filesystem>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

#include "impact_oscillator_closed_form.hpp"
#include "impactkit/analysis/bifurcation_diagram.hpp"
#include "impactkit/analysis/continuation.hpp"
#include "impactkit/analysis/impact_map.hpp"
#include "impactkit/analysis/poincare_map.hpp"
#include "impactkit/core/examples/examples.hpp"
#include "impactkit/laws/errors.hpp"
#include "scratch_path.hpp"
#include "text_file.hpp"

using namespace impactkit;
namespace fs = std::filesystem;
using test::readText;

namespace {

fs::path scratch(const std::string& name) {
  return test::scratchPath("bifurcation", name);
}

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> out;
  std::stringstream s(line);
  for (std::string cell; std::getline(s, cell, ',');) out.push_back(cell);
  return out;
}

struct Row {
  std::string direction;
  int index = 0, sample = 0;
  double parameter = 0.0, t = 0.0, phase = 0.0;
  std::vector<double> x;
};

std::vector<Row> readSamples(const fs::path& path) {
  std::stringstream in(readText(path));
  std::string line;
  std::getline(in, line);
  std::vector<Row> rows;
  while (std::getline(in, line)) {
    const auto c = split(line);
    Row r;
    r.direction = c[0];
    r.index = std::stoi(c[1]);
    r.parameter = std::stod(c[2]);
    r.sample = std::stoi(c[3]);
    r.t = std::stod(c[4]);
    r.phase = std::stod(c[5]);
    for (std::size_t k = 6; k < c.size(); ++k) r.x.push_back(std::stod(c[k]));
    rows.push_back(std::move(r));
  }
  return rows;
}

analysis::BifurcationOptions sweep(double from, double to, int values, const fs::path& out) {
  analysis::BifurcationOptions o;
  o.parameter = "omega";
  o.from = from;
  o.to = to;
  o.values = values;
  o.transient_periods = 100;
  o.sample_periods = 6;
  o.out = out;
  o.figure = false;
  o.threads = 1;
  return o;
}

}  // namespace

BOOST_AUTO_TEST_CASE(samples_on_the_stable_period_one_branch_are_the_closed_form_orbit) {
  // omega in [2.30, 2.50]: the period-1 orbit is stable (|mu| <= 0.9); after 100 transient
  // periods of each value, started from the previous value's end, every strobe sample is the
  // closed-form orbit's state at t = 0 mod T. 1e-9: the closed form is exact, the run's error is
  // the transient left (|mu|^100 of the previous value's distance) and the event location's
  // round-off; seen: ~1e-13.
  const auto dir = scratch("branch");
  const auto d = core::impactOscillatorExample();
  const auto out = analysis::runBifurcationDiagram(d, sweep(2.30, 2.50, 11, dir));
  BOOST_REQUIRE(out.complete);
  BOOST_TEST(out.values_failed == 0);
  const auto rows = readSamples(dir / "samples.csv");
  BOOST_REQUIRE(rows.size() == 11u * 6u);
  double worst = 0.0;
  for (const auto& r : rows) {
    core::ImpactOscillatorParameters par;
    par.omega = r.parameter;
    const test::ImpactOscillatorClosedForm o(par);
    // The closed form's (tau, v) from the impact of one period of the run (a guess only).
    const core::LinearLagrangianSystem sys(core::impactOscillatorExample(par));
    const auto imp = analysis::impactSection(sys, Eigen::Map<const Eigen::VectorXd>(r.x.data(), 2),
                                             0.0, o.T, {});
    BOOST_REQUIRE(imp.size() == 1u);
    const Eigen::Vector2d tv = o.solve({imp[0].phase, -imp[0].gamma_minus});
    BOOST_REQUIRE(o.residual(tv(0), tv(1)).norm() <= 1e-14);
    const Eigen::Vector2d ref = o.stateAtZero(tv(0), tv(1));
    const double err = std::max(std::abs(r.x[0] - ref(0)), std::abs(r.x[1] - ref(1)));
    worst = std::max(worst, err);
    BOOST_TEST_INFO("omega " << r.parameter << " sample " << r.sample);
    BOOST_TEST(err <= 1e-9);
    BOOST_TEST(std::abs(std::remainder(r.t, o.T)) <= 1e-9 * r.t);  // at a multiple of T
  }
  BOOST_TEST_MESSAGE("largest distance to the closed-form orbit: " << worst);
}

BOOST_AUTO_TEST_CASE(the_diagram_shows_the_period_doubling_near_2_555) {
  // The closed form's multiplier passes -1 between omega = 2.55 and 2.56
  // (test_periodic_orbit.cpp): one section point per value up to 2.54, two from 2.56 to 2.60
  // (the period-4 orbit follows near 2.605). Up only: started from rest at 2.60 (the down
  // sweep's first value) the run settles on another attractor that coexists with the period-2
  // orbit there (no period within 2000 periods; docs/periodic.md, "Basins").
  const auto dir = scratch("doubling");
  auto o = sweep(2.50, 2.60, 11, dir);
  o.sample_periods = 16;
  const auto out = analysis::runBifurcationDiagram(core::impactOscillatorExample(), o);
  BOOST_REQUIRE(out.complete);
  std::stringstream in(readText(dir / "values.jsonl"));
  int lines = 0;
  for (std::string line; std::getline(in, line);) {
    const auto j = nlohmann::json::parse(line);
    const double w = j["parameter"];
    const int distinct = j["distinct"];
    BOOST_TEST_INFO(j["direction"] << " omega = " << w << ": " << distinct);
    if (w <= 2.545) BOOST_TEST(distinct == 1);
    if (w >= 2.555) BOOST_TEST(distinct == 2);
    ++lines;
  }
  BOOST_TEST(lines == 11);
}

BOOST_AUTO_TEST_CASE(results_do_not_depend_on_threads_and_survive_interruption) {
  const auto d = core::impactOscillatorExample();
  auto base = sweep(2.40, 2.70, 24, scratch("t1"));
  base.up = base.down = true;
  base.blocks = 2;
  base.sample_periods = 8;
  base.transient_periods = 40;
  base.section = analysis::parseSection("impact[0]");
  BOOST_REQUIRE(analysis::runBifurcationDiagram(d, base).complete);
  const std::string samples = readText(base.out / "samples.csv");
  const std::string values = readText(base.out / "values.jsonl");
  BOOST_TEST(samples.size() > 1000u);

  auto two = base;
  two.out = scratch("t2");
  two.threads = 2;
  BOOST_REQUIRE(analysis::runBifurcationDiagram(d, two).complete);
  BOOST_TEST(readText(two.out / "samples.csv") == samples);
  BOOST_TEST(readText(two.out / "values.jsonl") == values);

  // Stopped after 10 values (the interrupt flag), then resumed with 2 threads.
  auto stopped = base;
  stopped.out = scratch("stopped");
  std::atomic<bool> stop{false};
  stopped.stop = &stop;
  stopped.on_progress = [&](std::size_t done, std::size_t) {
    if (done >= 10) stop = true;
  };
  const auto first = analysis::runBifurcationDiagram(d, stopped);
  BOOST_TEST(!first.complete);
  BOOST_TEST(first.interrupted);
  BOOST_TEST(first.values_done >= 10);
  BOOST_TEST(first.values_done < 48);
  stop = false;
  stopped.on_progress = nullptr;
  stopped.resume = true;
  stopped.threads = 2;
  BOOST_REQUIRE(analysis::runBifurcationDiagram(d, stopped).complete);
  BOOST_TEST(readText(stopped.out / "samples.csv") == samples);
  BOOST_TEST(readText(stopped.out / "values.jsonl") == values);

  // A kill -9 in the middle of writing: values.jsonl cut inside a line, samples.csv holding
  // rows of a value whose line never came. Resume gives the same files.
  auto killed = base;
  killed.out = scratch("killed");
  fs::create_directories(killed.out);
  fs::copy_file(base.out / "study.json", killed.out / "study.json");
  const auto cut_values = values.substr(0, values.find('\n', values.size() / 3) + 25);
  test::writeText(killed.out / "values.jsonl", cut_values);
  test::writeText(killed.out / "samples.csv", samples.substr(0, samples.size() / 2 + 7));
  killed.resume = true;
  BOOST_REQUIRE(analysis::runBifurcationDiagram(d, killed).complete);
  BOOST_TEST(readText(killed.out / "samples.csv") == samples);
  BOOST_TEST(readText(killed.out / "values.jsonl") == values);

  // Another study's directory is refused.
  auto other = base;
  other.out = base.out;
  other.values = 25;
  other.resume = true;
  try {
    (void)analysis::runBifurcationDiagram(d, other);
    BOOST_FAIL("no throw");
  } catch (const laws::InputError& e) {
    BOOST_TEST(e.field() == "monte_carlo.resume");
    BOOST_TEST(std::string(e.what()).find("values") != std::string::npos, e.what());
  }
}

BOOST_AUTO_TEST_CASE(bad_options_name_their_field) {
  const auto d = core::impactOscillatorExample();
  auto expect = [&](analysis::BifurcationOptions o, const std::string& field) {
    try {
      (void)analysis::runBifurcationDiagram(d, o);
      BOOST_FAIL("no throw for " << field);
    } catch (const laws::InputError& e) {
      BOOST_TEST(e.field() == field, e.what());
    }
  };
  const auto dir = scratch("bad");
  auto o = sweep(2.4, 2.5, 3, dir);
  auto p = o;
  p.parameter = "frequency";
  expect(p, "continuation.parameter");
  p = o;
  p.values = 0;
  expect(p, "bifurcation.values");
  p = o;
  p.sample_periods = 0;
  expect(p, "bifurcation.sample_periods");
  p = o;
  p.blocks = 4;
  expect(p, "bifurcation.blocks");
  p = o;
  p.coordinate = "q3";
  expect(p, "bifurcation.coordinate");
  p = o;
  p.section = {analysis::SectionKind::Impact, 2};
  expect(p, "bifurcation.section");
  p = o;
  p.from = -1.0;
  expect(p, "continuation.parameter");
  BOOST_CHECK_THROW((void)analysis::parseSection("impact[x]"), laws::InputError);
}

BOOST_AUTO_TEST_CASE(overlay_points_are_the_orbits_section_points) {
  // A branches.csv as impactkit continue writes it (columns in its order): a period-2 point's
  // section points are x and P(x) at its parameter (the stroboscopic map run separately).
  const auto dir = scratch("overlay");
  fs::create_directories(dir);
  test::writeText(dir / "branches.csv",
                  "branch,point,parameter,period_multiple,norm,stable,x_0,x_1,mu_0_re,mu_0_im,"
                  "mu_1_re,mu_1_im,event\n"
                  "0,0,2.56,2,0.6,1,-0.52,0.05,0.4,0.1,0.4,-0.1,start\n"
                  "0,1,2.57,2,0.6,0,-0.50,0.06,0.4,0.1,0.4,-0.1,\n");
  const auto d = core::impactOscillatorExample();
  const auto param = analysis::parseSystemParameter("omega");
  const auto pts = analysis::overlayBranches(dir / "branches.csv", d, param, {},
                                             analysis::BifurcationOptions{}.simulation);
  BOOST_REQUIRE(pts.size() == 2u);
  for (const auto& p : pts) {
    BOOST_REQUIRE(p.section.size() == 2u);
    const auto sys = analysis::systemAtParameter(param, d, p.parameter, true);
    const analysis::StroboscopicMap P1(sys, {});
    const Eigen::VectorXd x1 = P1(p.section[0].x);
    BOOST_TEST((p.section[1].x - x1).lpNorm<Eigen::Infinity>() <= 1e-12);
  }
  BOOST_TEST(pts[0].stable);
  BOOST_TEST(!pts[1].stable);
  BOOST_TEST(pts[0].section[0].x(0) == -0.52);
}

namespace {

// The section points x, P(x), ..., P^{k-1}(x) of the period-k orbit shot at p from the
// continued point nearest in p, with the spectral radius rho of its monodromy DP_k and the
// condition number kappa of its eigenvector matrix: near the orbit |P_k^m(x) - x*| <= kappa
// rho^m |x - x*| to first order.
struct BranchOrbit {
  std::vector<Eigen::VectorXd> points;
  double rho = 0.0, kappa = 1.0;
  bool stable = false;
};

BranchOrbit branchOrbitAt(const analysis::ContinuationBranch& b, double p) {
  const auto param = analysis::parseSystemParameter("omega");
  const auto* near = &b.points.front();
  for (const auto& q : b.points)
    if (std::abs(q.parameter - p) < std::abs(near->parameter - p)) near = &q;
  const core::LinearLagrangianSystem sys =
      analysis::systemAtParameter(param, core::impactOscillatorExample(), p);
  analysis::PoincareMapOptions mo;
  mo.period_multiple = b.period_multiple;
  const analysis::StroboscopicMap Pk(sys, mo), P1(sys, {});
  const auto orbit = analysis::findPeriodicOrbit(Pk, near->x);
  // The same branch: within twice the branch's slope |dx/dp| (its tangent) times |p - p_near|.
  const Eigen::Index n = near->x.size();
  const double slope = near->tangent.head(n).lpNorm<Eigen::Infinity>() / std::abs(near->tangent(n));
  BOOST_TEST_INFO("omega " << p << " from the continued point at " << near->parameter);
  BOOST_TEST((orbit.x0 - near->x).lpNorm<Eigen::Infinity>() <=
             2.0 * slope * std::abs(p - near->parameter) + 1e-9);
  BranchOrbit out;
  out.points.push_back(orbit.x0);
  for (int i = 1; i < b.period_multiple; ++i) out.points.push_back(P1(out.points.back()));
  const Eigen::EigenSolver<Eigen::MatrixXd> es(orbit.monodromy);
  out.rho = es.eigenvalues().cwiseAbs().maxCoeff();
  const Eigen::JacobiSVD<Eigen::MatrixXcd> svd(es.eigenvectors());
  out.kappa = svd.singularValues()(0) / svd.singularValues().tail(1)(0);
  out.stable = orbit.stable;
  return out;
}

double distanceTo(const BranchOrbit& o, const Eigen::VectorXd& x) {
  double d = std::numeric_limits<double>::infinity();
  for (const auto& p : o.points) d = std::min(d, (x - p).lpNorm<Eigen::Infinity>());
  return d;
}

}  // namespace

BOOST_AUTO_TEST_CASE(brute_force_samples_lie_on_the_stable_continued_branches) {
  // The period-1 branch of the impact oscillator continued over omega in [2.40, 2.60] with the
  // period-2 branch switched at its period doubling (2.5558; that branch is stable up to its
  // own doubling at 2.6047), and an up sweep of the brute-force diagram over the same range
  // (41 values, 200 transient periods, 4 samples each).
  //
  // Stable stretches: each sample of a value must lie on one of the k section points of the
  // stable branch there (the orbit at that value shot from the nearest continued point, so its
  // accuracy is the shooting's 1e-12), within what both computations allow:
  //   tol = kFloor + kappa rho^(n / k) D,
  // the first-order distance left after n periods of the chain's run from its start state at
  // distance D (the previous value's last state; the master's initial state for the first), rho
  // and kappa the spectral radius and eigenvector conditioning of DP_k (a non-normal monodromy
  // can grow a distance by kappa before it decays). kFloor = 1e-9 covers the two computations'
  // round-off (shooting to 1e-12, event location of the exact integrator ~1e-13 per impact,
  // seen 5e-12 in the closed-form test above). Near the period doubling rho -> 1 and the bound
  // grows accordingly (slow convergence there is real, not a tolerance widened to pass).
  //
  // Unstable stretch (the period-1 branch past 2.5558): no sample lies on it, i.e. each sample
  // is farther from it than tol. Given the stable check this follows wherever the two orbits are
  // more than 2 tol apart, so it is checked only there (near the doubling they are closer than
  // the samples' own accuracy and the question cannot be decided from the samples).
  auto o = analysis::ContinuationOptions{};
  o.parameter = analysis::parseSystemParameter("omega");
  o.from = 2.40;
  o.to = 2.60;
  o.switch_branches = true;
  o.max_period_multiple = 2;
  o.max_step = 0.02;
  const auto d = core::impactOscillatorExample();
  const core::LinearLagrangianSystem sys0 = analysis::systemAtParameter(o.parameter, d, o.from);
  const Eigen::VectorXd guess = analysis::stroboscopicTransient(analysis::StroboscopicMap(sys0, {}),
                                                                Eigen::Vector2d(0, 0), 100);
  const auto cont = analysis::continuePeriodicOrbit(d, guess, o);
  BOOST_REQUIRE(cont.branches.size() == 2u);
  const auto& b1 = cont.branches[0];
  const auto& b2 = cont.branches[1];
  const auto& pd = b1.points[static_cast<std::size_t>(b2.parent_point)];
  BOOST_REQUIRE((pd.event == analysis::ContinuationEvent::PeriodDoubling));
  const double omega_pd = pd.parameter;

  const auto dir = scratch("agree");
  auto bo = sweep(2.40, 2.60, 41, dir);
  bo.transient_periods = 200;
  bo.sample_periods = 4;
  BOOST_REQUIRE(analysis::runBifurcationDiagram(d, bo).complete);
  const auto rows = readSamples(dir / "samples.csv");
  BOOST_REQUIRE(rows.size() == 41u * 4u);
  constexpr double kFloor = 1e-9;
  Eigen::VectorXd start(2);
  start << d.master->q0, d.master->u0;
  int tight = 0, checked_unstable = 0, values = 0;
  double worst_ratio = 0.0;
  for (std::size_t r0 = 0; r0 < rows.size(); r0 += 4) {
    const double p = rows[r0].parameter;
    const bool doubled = p > omega_pd;
    const BranchOrbit stable = branchOrbitAt(doubled ? b2 : b1, p);
    BOOST_TEST_INFO("omega " << p);
    BOOST_TEST(stable.stable);
    const double D = distanceTo(stable, start);
    const double T = 2.0 * std::numbers::pi / p;
    for (std::size_t r = r0; r < r0 + 4; ++r) {
      const Eigen::VectorXd x = Eigen::Map<const Eigen::VectorXd>(rows[r].x.data(), 2);
      const int periods = static_cast<int>(std::lround(rows[r].t / T));
      const int k = doubled ? 2 : 1;
      const double tol = kFloor + stable.kappa * std::pow(stable.rho, periods / k) * D;
      const double dist = distanceTo(stable, x);
      BOOST_TEST_INFO("omega " << p << " sample " << rows[r].sample << ": rho " << stable.rho
                               << ", kappa " << stable.kappa << ", D " << D);
      BOOST_TEST(dist <= tol);
      worst_ratio = std::max(worst_ratio, dist / tol);
      if (tol <= 1e-8) ++tight;
      if (doubled) {
        const BranchOrbit unstable = branchOrbitAt(b1, p);
        BOOST_TEST(!unstable.stable);
        const double separation = distanceTo(unstable, stable.points[0]);
        if (separation > 2.0 * tol) {
          BOOST_TEST(distanceTo(unstable, x) > tol);
          ++checked_unstable;
        }
      }
      start = x;  // the last sample is the state the next value starts from
    }
    ++values;
  }
  BOOST_TEST_MESSAGE(values << " values; " << tight << " of " << rows.size()
                            << " samples checked to <= 1e-8; largest distance / tolerance "
                            << worst_ratio << "; " << checked_unstable
                            << " samples checked off the unstable period-1 orbit");
  // Most samples are far from the doubling, where the bound is the floor.
  BOOST_TEST(tight >= 120);
  BOOST_TEST(checked_unstable >= 24);
}
