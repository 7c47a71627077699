#define BOOST_TEST_MODULE proofs_checks.corollary1_continuity
#include <boost/test/unit_test.hpp>

#include <cmath>

#include "impactkit/core/examples.hpp"
#include "impactkit/core/system_file.hpp"
#include "impactkit/proofs_checks/corollary1_continuity.hpp"

using namespace impactkit;

namespace {

core::SystemDescription nonmonotone() {
  return core::readSystemFile(std::string(IMPACTKIT_SOURCE_DIR) +
                              "/tests/data/coupled_nonmonotone.yaml");
}

// Both contacts impacting at t = 0.3 (or contact 0 alone): a hand-built chi.
core::EventLog impactLog(bool both) {
  core::EventLog log(2);
  log.append({0.3, 0, core::EventKind::Impact, NAN, NAN});
  if (both) log.append({0.3, 1, core::EventKind::Impact, NAN, NAN});
  return log;
}

proofs_checks::Corollary1Options handBuilt(bool both) {
  proofs_checks::Corollary1Options o;
  o.t_end = 1.0;
  o.directions = 4;
  o.log = impactLog(both);
  // gamma = W^T u = (-1, -0.8) at t = 0: both contacts approach their stops at the impact.
  o.base = core::InitialState{Eigen::Vector2d(0.0, 0.0), Eigen::Vector2d(-1.0, 0.0)};
  o.master_contrast = false;
  return o;
}

}  // namespace

BOOST_AUTO_TEST_CASE(undamped_free_slaves_keep_their_distance) {
  // No events and C = 0: the two slaves are free solutions of M q'' + K q = f, their difference
  // conserves the energy 1/2 |v|_M^2 + 1/2 |e|_K^2 exactly (closed form), so dist(t) = dist(0).
  auto d = nonmonotone();
  d.C.setZero();
  d.allow_undamped = true;
  const core::LinearLagrangianSystem s(d);
  const core::InitialState a{Eigen::Vector2d(0.1, -0.2), Eigen::Vector2d(0.3, 0.0)};
  const core::InitialState b{Eigen::Vector2d(0.1 + 1e-3, -0.2), Eigen::Vector2d(0.3, 2e-3)};
  const auto r = proofs_checks::slavePairDistance(
      s, core::EventLog(2), a, b, 10.0, proofs_checks::Corollary1Options::tightSimulation());
  BOOST_TEST(r.dist.size() > 900u);
  BOOST_TEST(r.dist.front() == std::sqrt(1e-6 + 4e-6), boost::test_tools::tolerance(1e-12));
  for (double x : r.dist) BOOST_TEST(x == r.dist.front(), boost::test_tools::tolerance(1e-7));
}

BOOST_AUTO_TEST_CASE(double_mass_passes) {
  const core::LinearLagrangianSystem s(core::doubleMassExample());
  proofs_checks::Corollary1Options o;
  o.t_end = 20.0;
  const auto r = proofs_checks::checkCorollary1(s, o);
  BOOST_TEST((r.status == proofs_checks::CheckStatus::Pass), r.message);
  BOOST_TEST(r.figures.at("log_events") > 10.0);  // the master's chi really switches
  // Damping C > 0 makes the distance shrink, not merely stay (V' = -v^T C v).
  BOOST_TEST(r.figures.at("slave_max_ratio_delta_1e-04") <= 1.0 + 1e-9);
  BOOST_TEST(r.figures.at("slave_max_ratio_delta_1e-06") <= 1.0 + 1e-3);
}

BOOST_AUTO_TEST_CASE(nonmonotone_coupled_law_fails_at_a_double_impact) {
  // Poisson (0.9, 0.1) on two contacts with normalised coupling 0.8 is not maximal monotone (A3
  // fails): the double impact at t = 0.3 expands the distance of nearby slaves.
  const core::LinearLagrangianSystem s(nonmonotone());
  const auto r = proofs_checks::checkCorollary1(s, handBuilt(true));
  BOOST_TEST((r.status == proofs_checks::CheckStatus::Fail), r.message);
  // far beyond the integration allowance (1e-9 absolute on distances 1e-4 and 1e-6)
  BOOST_TEST(r.figures.at("slave_max_ratio_delta_1e-04") > 1.01);
  BOOST_TEST(r.figures.at("slave_max_ratio_delta_1e-06") > 1.01);
}

BOOST_AUTO_TEST_CASE(same_system_single_contact_impacts_pass) {
  // Control: the same slaves with only contact 0 impacting; a single-contact Poisson law with
  // 0 <= e <= 1 is monotone, so the failure above is the coupled law's.
  const core::LinearLagrangianSystem s(nonmonotone());
  const auto r = proofs_checks::checkCorollary1(s, handBuilt(false));
  BOOST_TEST((r.status == proofs_checks::CheckStatus::Pass), r.message);
}

BOOST_AUTO_TEST_CASE(beam_master_grazing_contrast_follows_the_square_root_law) {
  // Near a grazing impact the impact velocity is sqrt(2 a |min g|) ~ sqrt(delta) (hand-derived from
  // g(t) ~ min g + a (t - t*)^2 / 2), so the master's dist(T) / dist(0) grows like delta^-1/2: a
  // factor 10 per factor 100 in delta. The slaves under the grazing run's chi stay below 1.
  const core::LinearLagrangianSystem s(core::beamExample());
  proofs_checks::Corollary1Options o;
  o.t_end = 5.0;
  const auto r = proofs_checks::checkCorollary1(s, o);
  BOOST_TEST((r.status == proofs_checks::CheckStatus::Pass), r.message);
  BOOST_TEST(r.figures.at("master_contrast_shown") == 1.0, r.message);
  BOOST_TEST(r.figures.at("graze_impact_velocity") < 1e-6);  // the reference run only touches
  const double r4 = r.figures.at("master_ratio_delta_1e-04");
  const double r6 = r.figures.at("master_ratio_delta_1e-06");
  const double r8 = r.figures.at("master_ratio_delta_1e-08");
  BOOST_TEST(r6 / r4 == 10.0, boost::test_tools::tolerance(0.1));
  BOOST_TEST(r8 / r6 == 10.0, boost::test_tools::tolerance(0.1));
  BOOST_TEST(r.figures.at("slave_contrast_max_ratio") <= 1.0 + 1e-6);
}
