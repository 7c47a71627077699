#define BOOST_TEST_MODULE analysis.robustness_study
#include <boost/test/unit_test.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <random>
#include <string>
#include <vector>

#include "impactkit/analysis/monte_carlo.hpp"
#include "impactkit/analysis/robustness_study.hpp"
#include "impactkit/core/engine/master_simulation.hpp"
#include "impactkit/core/engine/slave_simulation.hpp"
#include "impactkit/core/examples/examples.hpp"
#include "impactkit/laws/errors.hpp"
#include "scratch_path.hpp"
#include "text_file.hpp"

// The noise-level study (analysis/robustness_study.hpp, docs/robustness.md "The noise-level
// study"), against independent runs of simulateMaster / simulateSlave, against itself with
// another thread count or resumed, and against the derived small-jitter slope 2.

using namespace impactkit;
namespace fs = std::filesystem;
using json = nlohmann::json;

namespace {

fs::path scratch(const std::string& name) {
  return test::scratchPath("analysis_robustness", name);
}

analysis::RobustnessOptions baseOptions(const fs::path& out, double T) {
  analysis::RobustnessOptions o;
  o.t_end = T;
  o.simulation.integrator.kind = core::IntegratorKind::Exact;
  o.out = out;
  o.figure = false;
  o.threads = 1;
  return o;
}

/// trials.jsonl keyed by (study, trial).
std::map<std::pair<int, int>, json> trialLines(const fs::path& dir) {
  std::map<std::pair<int, int>, json> lines;
  std::ifstream in(dir / "trials.jsonl");
  std::string line;
  while (std::getline(in, line)) {
    const auto j = json::parse(line);
    lines[{j["study"].get<int>(), j["trial"].get<int>()}] = j;
  }
  return lines;
}

json summaryResults(const fs::path& dir) {
  return json::parse(test::readText(dir / "summary.json"))["results"];
}

}  // namespace

// Zero noise: every trial is the slave replayed from the master's true log, i.e. exactly
// simulateSlave(true log) from the same initial state; V formed from the grid samples of an
// independent master run must equal the study's bit for bit (floor, V_end, the envelope), for
// the plain and the gated observer (no noise: the gate accepts everything, docs/robustness.md).
void checkZeroNoise(bool box, const std::vector<core::GatingKind>& gates) {
  const auto desc = core::doubleMassExample();
  const core::LinearLagrangianSystem sys(desc);
  const double T = 100.0;
  auto o = baseOptions(scratch(box ? "zero_box" : "zero"), T);
  o.noise = {{"jitter", {0.0}}, {"miss", {0.0}}};
  o.gating = gates;
  o.trials = 2;
  if (box) o.box.assign(4, {-1.0, 1.0});
  fs::remove_all(o.out);
  const auto outcome = analysis::runRobustnessStudy(desc, o);
  BOOST_TEST(outcome.complete);
  BOOST_TEST(outcome.trials_failed == 0);

  // The independent runs.
  core::SimulationOptions so;
  so.integrator.kind = core::IntegratorKind::Exact;
  std::map<double, std::pair<Eigen::VectorXd, Eigen::VectorXd>> master;
  core::RunHooks mh;
  mh.on_sample = [&](const core::Sample& s) {
    if (s.kind == core::SampleKind::Grid) master[s.t] = {s.q_m, s.u_m};
  };
  const auto truth = core::simulateMaster(sys, *desc.master, T, so, mh).log;
  const auto lines = trialLines(o.out);
  const int studies = 2 * static_cast<int>(gates.size());
  BOOST_TEST_REQUIRE(lines.size() == static_cast<std::size_t>(2 * studies));
  for (int trial = 0; trial < 2; ++trial) {
    // montecarlo's draw of trial `trial` (stream 2): the slave state plus a uniform box offset.
    std::mt19937_64 rng(analysis::streamSeed(o.seed, 2, static_cast<std::uint64_t>(trial)));
    Eigen::VectorXd x(4);
    x << desc.slave->q0, desc.slave->u0;
    for (int k = 0; k < 4 && box; ++k)
      x(k) += std::uniform_real_distribution<double>(-1.0, 1.0)(rng);
    std::vector<double> V;
    core::RunHooks sh;
    sh.on_sample = [&](const core::Sample& s) {
      if (s.kind != core::SampleKind::Grid) return;
      const auto& m = master.at(s.t);
      V.push_back(sys.incrementalEnergy(m.first - s.q_s, m.second - s.u_s));
    };
    (void)core::simulateSlave(sys, truth, core::InitialState{x.head(2), x.tail(2)}, T, so, {}, sh);
    BOOST_TEST_REQUIRE(V.size() == master.size());
    std::vector<double> tail;
    std::size_t k = 0;
    for (const auto& entry : master) {
      if (entry.first >= (1.0 - 1.0 / 3.0) * T) tail.push_back(V[k]);
      ++k;
    }
    std::sort(tail.begin(), tail.end());
    const double h = 0.5 * static_cast<double>(tail.size() - 1);
    const auto lo = static_cast<std::size_t>(std::floor(h));
    const double floor = tail[lo] + (h - static_cast<double>(lo)) *
                                        (tail[std::min(lo + 1, tail.size() - 1)] - tail[lo]);
    for (int study = 0; study < studies; ++study) {
      const auto& j = lines.at({study, trial});
      BOOST_TEST(j["status"] == "ok");
      BOOST_TEST(j["V_floor"].get<double>() == floor);  // bit for bit
      BOOST_TEST(j["V_end"].get<double>() == V.back());
      BOOST_TEST(j["V0"].get<double>() == V.front());
      BOOST_TEST(j["rejected"].get<long>() == 0);
      const auto& env = j["V_envelope"];
      BOOST_TEST(env.front().get<double>() == V.front());
      BOOST_TEST(env.back().get<double>() == V.back());
    }
    BOOST_TEST_MESSAGE("trial " << trial << ": noiseless floor " << floor << ", V(T) " << V.back());
  }
}

BOOST_AUTO_TEST_CASE(zero_noise_reproduces_the_noiseless_observer_bit_for_bit) {
  // Random initial states (montecarlo's box), the plain observer.
  checkZeroNoise(true, {core::GatingKind::None});
  // The system's slave state, plain and gated: with no noise the gate accepts everything
  // (from a far random state it may not: docs/robustness.md, "The noise-level study").
  checkZeroNoise(false, {core::GatingKind::None, core::GatingKind::Window});
}

// Any trial depends only on (seed, sub-study, trial): threads 1 and 2 give the same lines and
// the same results; an interrupted study (lines missing, a torn last line) resumed gives them
// too; a resume with another option is refused, naming that option.
BOOST_AUTO_TEST_CASE(same_seed_same_study_for_threads_and_resume) {
  const auto desc = core::doubleMassExample();
  auto make = [&](const std::string& name, int threads) {
    auto o = baseOptions(scratch(name), 60.0);
    o.noise = {{"jitter", {0.0, 1e-4}}, {"miss", {0.05}}};
    o.gating = {core::GatingKind::None, core::GatingKind::Window};
    o.trials = 3;
    o.box.assign(4, {-1.0, 1.0});
    o.threads = threads;
    fs::remove_all(o.out);
    return o;
  };
  const auto one = make("threads1", 1), two = make("threads2", 2);
  (void)analysis::runRobustnessStudy(desc, one);
  (void)analysis::runRobustnessStudy(desc, two);
  const auto a = trialLines(one.out), b = trialLines(two.out);
  BOOST_TEST_REQUIRE(a.size() == 18u);
  BOOST_TEST((a == b));
  BOOST_TEST((summaryResults(one.out) == summaryResults(two.out)));
  // Not every level is the noiseless one: the noise did something.
  BOOST_TEST(a.at({0, 0})["V_floor"] != a.at({2, 0})["V_floor"]);
  BOOST_TEST(a.at({4, 0})["missed"].get<long>() > 0);

  // Resume: keep 7 lines and half of the 8th.
  const auto path = one.out / "trials.jsonl";
  std::vector<std::string> kept;
  {
    std::ifstream in(path);
    std::string line;
    while (std::getline(in, line)) kept.push_back(line);
  }
  {
    std::ofstream out(path, std::ios::trunc);
    for (int k = 0; k < 7; ++k) out << kept[static_cast<std::size_t>(k)] << "\n";
    out << kept[7].substr(0, kept[7].size() / 2);
  }
  auto again = one;
  again.resume = true;
  const auto outcome = analysis::runRobustnessStudy(desc, again);
  BOOST_TEST(outcome.complete);
  BOOST_TEST((trialLines(one.out) == a));
  BOOST_TEST((summaryResults(one.out) == summaryResults(two.out)));

  auto other = one;
  other.resume = true;
  other.trials = 4;
  try {
    (void)analysis::runRobustnessStudy(desc, other);
    BOOST_ERROR("a mismatched resume was accepted");
  } catch (const laws::InputError& e) {
    BOOST_TEST(e.field() == "monte_carlo.resume");
    BOOST_TEST(e.message().find("trials is 3 there, 4 here") != std::string::npos, e.message());
  }
}

// The small-jitter slope (docs/robustness.md, "Expected small-noise slopes"): V_floor ~ sigma^2.
// The study's own fit over every trial's floor (3 levels x 3 trials, as the test of 1c322a3:
// double mass, 300 s, exact, the system's slave state) must contain 2 in its 95 % CI, and the
// CI must be narrow enough to say something.
BOOST_AUTO_TEST_CASE(the_studys_jitter_slope_is_two_within_its_ci) {
  auto o = baseOptions(scratch("slope"), 300.0);
  o.noise = {{"jitter", {1e-5, 1e-4, 1e-3}}};
  o.gating = {core::GatingKind::None};
  o.trials = 3;
  o.threads = 2;
  fs::remove_all(o.out);
  (void)analysis::runRobustnessStudy(core::doubleMassExample(), o);
  const auto fits = summaryResults(o.out)["fits"];
  BOOST_TEST_REQUIRE(fits.size() == 1u);
  const auto& t = fits[0]["trial_floor_fit"];
  const auto& m = fits[0]["median_floor_fit"];
  BOOST_TEST_MESSAGE("trial floors: slope " << t["slope"] << " +- " << t["ci95_half_width"]
                                            << "; medians: slope " << m["slope"] << " +- "
                                            << m["ci95_half_width"]);
  BOOST_TEST(t["points"].get<int>() == 9);
  BOOST_TEST(std::abs(t["slope"].get<double>() - 2.0) <= t["ci95_half_width"].get<double>());
  BOOST_TEST(t["ci95_half_width"].get<double>() < 0.5);
  BOOST_TEST(std::abs(m["slope"].get<double>() - 2.0) <= m["ci95_half_width"].get<double>());
}

// fitLine against a closed form: exact points give the exact line and a zero-width CI; the
// half-width of a known data set against its hand computation (t_{0.975,2} = 4.302652730).
BOOST_AUTO_TEST_CASE(fit_line_closed_form) {
  const auto exact = analysis::fitLine({0, 1, 2, 3}, {1, 3, 5, 7});
  BOOST_TEST(exact.slope == 2.0, boost::test_tools::tolerance(1e-14));
  BOOST_TEST(exact.intercept == 1.0, boost::test_tools::tolerance(1e-14));
  BOOST_TEST(exact.half_width == 0.0);
  // y = 0, 1, 1, 2 at x = 0..3: b = 0.6, residuals -0.1, 0.3, -0.3, 0.1 (ssr 0.2), sxx 5,
  // se = sqrt(0.2 / 2 / 5).
  const auto f = analysis::fitLine({0, 1, 2, 3}, {0, 1, 1, 2});
  BOOST_TEST(f.slope == 0.6, boost::test_tools::tolerance(1e-14));
  BOOST_TEST(f.half_width == 4.302652729911275 * std::sqrt(0.02),
             boost::test_tools::tolerance(1e-9));
  BOOST_TEST(std::isnan(analysis::fitLine({0, 1}, {0, 1}).half_width));
}

BOOST_AUTO_TEST_CASE(bad_options_name_their_field) {
  auto field = [](auto change) {
    auto o = baseOptions(scratch("bad"), 10.0);
    o.noise = {{"jitter", {0.0}}};
    change(o);
    try {
      (void)analysis::runRobustnessStudy(core::doubleMassExample(), o);
    } catch (const laws::InputError& e) {
      return e.field();
    }
    return std::string("(none)");
  };
  BOOST_TEST(field([](auto& o) { o.noise.clear(); }) == "robustness.noise");
  BOOST_TEST(field([](auto& o) { o.noise = {{"jitter", {-1.0}}}; }) == "robustness.jitter");
  BOOST_TEST(field([](auto& o) { o.noise = {{"swap", {2.0}}}; }) == "robustness.swap");
  BOOST_TEST(field([](auto& o) { o.noise = {{"colour", {1.0}}}; }) == "robustness.noise");
  BOOST_TEST(field([](auto& o) { o.trials = 0; }) == "robustness.trials");
  BOOST_TEST(field([](auto& o) { o.tail_fraction = 0.0; }) == "robustness.tail_fraction");
  BOOST_TEST(field([](auto& o) { o.v_sync = -1.0; }) == "robustness.v_sync");
  BOOST_TEST(field([](auto& o) { o.gate.ratio = 0.0; }) == "slave_options.gating.ratio");
  BOOST_TEST(field([](auto& o) { o.box.assign(3, {0.0, 1.0}); }) == "robustness.box");
  BOOST_TEST(field([](auto& o) { o.gating.clear(); }) == "robustness.gating");
}
