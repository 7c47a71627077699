#define BOOST_TEST_MODULE proofs_checks.corollary1_continuity
#include <boost/test/unit_test.hpp>

#include <Eigen/Dense>
#include <cmath>
#include <numbers>

#include "impactkit/core/engine/master_simulation.hpp"
#include "impactkit/core/examples/examples.hpp"
#include "impactkit/core/io/system_file.hpp"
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
  // (c): M diagonal and W = I make G diagonal: the two impact orders commute, dist(T) -> 0.
  BOOST_TEST(r.figures.at("corner_coupling") == 0.0);
  BOOST_TEST(r.figures.at("corner_order_matters") == 0.0, r.message);
  BOOST_TEST(r.figures.at("corner_dist_T_delta_1e-08") < 1e-6, r.message);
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

namespace {

// A unit point mass in the plane, q = (x, y), M = I, K = I (omega = 1), C = 0, no forcing,
// between two walls through the origin with unit normals n1 = (0, 1) (the floor, g_1 = y) and
// n2 = (-sin theta, cos theta) (g_2 = n2 . q): G = W^T W = [[1, c], [c, 1]], c = cos theta.
// theta = 90 deg: M-orthogonal walls (G diagonal).
core::SystemDescription pointMassCorner(double theta, double restitution,
                                        const Eigen::Vector2d& corner = Eigen::Vector2d::Zero()) {
  core::SystemDescription s;
  s.name = "point-mass-corner";
  s.M = Eigen::Matrix2d::Identity();
  s.C = Eigen::Matrix2d::Zero();
  s.K = Eigen::Matrix2d::Identity();
  s.W.resize(2, 2);
  s.W << 0.0, -std::sin(theta), 1.0, std::cos(theta);
  s.g_r = -s.W.transpose() * corner;  // the walls meet at `corner`
  s.forcing = core::HarmonicSignal(2);
  s.gap_offset = core::HarmonicSignal(2);
  s.impact_law = {laws::ImpactLawKind::Newton, Eigen::Vector2d::Constant(restitution)};
  s.allow_undamped = true;
  s.master = core::InitialState{Eigen::Vector2d(-0.5, 1.0), Eigen::Vector2d(0.3, -0.4)};
  return s;
}

// The corner state: q at the corner (both gaps 0), gamma = W^T u = (-s, -s).
core::InitialState cornerVelocity(const core::SystemDescription& d, double s,
                                  const Eigen::Vector2d& corner = Eigen::Vector2d::Zero()) {
  const Eigen::Vector2d u = d.W.transpose().partialPivLu().solve(Eigen::Vector2d(-s, -s));
  return {corner, u};
}

const std::vector<double> kDeltas = {1e-4, 1e-6, 1e-8};

}  // namespace

BOOST_AUTO_TEST_CASE(coupled_elastic_corner_jumps_by_the_difference_of_the_reflections) {
  // Hand-derived: with gamma- = (-s, -s) and e = 1, hitting wall 1 first reflects u to
  // R1 u = u - 2 (n1 . u) n1 = u + 2 s n1, whose n2 . R1 u = -s + 2 s c >= 0 for c >= 1/2: no
  // second impact. Wall 2 first: R2 u = u + 2 s n2, no second impact. So the two post-impact
  // velocities differ by 2 s (n1 - n2), |.| = 2 s sqrt(2 (1 - c)), for every delta > 0. With
  // M = K = I the energy norm of the difference of two free flights is conserved, and both
  // leave the corner radially (no further impact before T = 1), so dist(T) -> 2 s sqrt(2(1-c)).
  const double theta = std::numbers::pi / 4.0, c = std::cos(theta), sp = 1.0;
  const auto d = pointMassCorner(theta, 1.0);
  const core::LinearLagrangianSystem s(d);
  const auto opt = proofs_checks::Corollary1Options::tightSimulation();
  const auto corner = proofs_checks::cornerThrough(s, 0, 1, cornerVelocity(d, sp), 0.5);
  BOOST_TEST_REQUIRE(corner.has_value());
  BOOST_TEST(corner->coupling == c, boost::test_tools::tolerance(1e-14));
  const auto jump = proofs_checks::cornerJump(s, *corner, kDeltas, 1.0, opt);
  const double closed = 2.0 * sp * std::sqrt(2.0 * (1.0 - c));
  for (std::size_t k = 0; k < kDeltas.size(); ++k) {
    BOOST_TEST(jump.first_minus[k] == 0);  // x - delta dir: wall 1 first
    BOOST_TEST(jump.first_plus[k] == 1);   // x + delta dir: wall 2 first
    BOOST_TEST(jump.dist0[k] == 2.0 * kDeltas[k], boost::test_tools::tolerance(1e-9));
    // O(delta) from the offset of the impact points, plus the integration error
    BOOST_TEST(std::abs(jump.distT[k] - closed) <= 10.0 * kDeltas[k] + 1e-9,
               "delta " << kDeltas[k] << ": " << jump.distT[k] << " vs " << closed);
  }
  // The state itself after the corner (wall 1 first, delta = 1e-8) against the closed form
  // q(T) = R1 u sin(T - t*), u(T) = R1 u cos(T - t*).
  const Eigen::Vector2d n1(0.0, 1.0);
  const Eigen::Vector2d R1u = cornerVelocity(d, sp).u0 + 2.0 * sp * n1;
  const core::InitialState xm{corner->x.q0 - 1e-8 * corner->dir.q0,
                              corner->x.u0 - 1e-8 * corner->dir.u0};
  const auto run = core::simulateMaster(s, xm, 1.0, opt);
  BOOST_TEST((run.final_state.q_m - R1u * std::sin(0.5)).norm() < 1e-7);
  BOOST_TEST((run.final_state.u_m - R1u * std::cos(0.5)).norm() < 1e-7);
}

BOOST_AUTO_TEST_CASE(orthogonal_elastic_corner_keeps_the_distance) {
  // theta = 90 deg: n1 = (0, 1), n2 = (-1, 0), G = I. The walls act on x and y separately, and
  // by the method of images y = |y_free|, x = -|x_free|: after both impacts (in either order)
  // each state is the free flight with both coordinates flipped, an isometry of the energy
  // norm, and the free flight conserves it (M = K = I, C = 0): dist(T) = dist(0) = 2 delta.
  const auto d = pointMassCorner(std::numbers::pi / 2.0, 1.0);
  const core::LinearLagrangianSystem s(d);
  const auto corner = proofs_checks::cornerThrough(s, 0, 1, cornerVelocity(d, 1.0), 0.5);
  BOOST_TEST_REQUIRE(corner.has_value());
  BOOST_TEST(std::abs(corner->coupling) < 1e-15);
  const auto jump = proofs_checks::cornerJump(s, *corner, kDeltas, 1.0,
                                              proofs_checks::Corollary1Options::tightSimulation());
  for (std::size_t k = 0; k < kDeltas.size(); ++k) {
    BOOST_TEST(jump.first_minus[k] == 0);
    BOOST_TEST(jump.first_plus[k] == 1);
    BOOST_TEST(jump.distT[k] == jump.dist0[k], boost::test_tools::tolerance(1e-3));
  }
}

BOOST_AUTO_TEST_CASE(coupled_plastic_corner_jumps_by_the_hand_derived_amount) {
  // e = 0: wall 1 first projects u to u + s n1 (gamma = (0, -s (1 - c))), then wall 2 closes
  // with wall 1 still closed: the LCP on {1, 2} gives Lambda = (0, s (1 - c)) (gamma_1+ = s c
  // (1 - c) >= 0), u_a = u + s n1 + s (1 - c) n2; the other order u_b = u + s n2 + s (1 - c) n1.
  // u_a - u_b = s c (n1 - n2), |.| = s c sqrt(2 (1 - c)). The walls meet at (0, -0.5), below
  // the centre of the spring, which pulls each run off the wall it leaves tangentially: both
  // then fly freely, and the energy norm of the difference of two free flights is conserved
  // (M = K = I). (With the corner at the centre the runs would slide along a wall with lambda
  // identically 0, a degenerate root CVODE rejects.)
  const double theta = std::numbers::pi / 4.0, c = std::cos(theta), sp = 1.0;
  const Eigen::Vector2d qc(0.0, -0.5);
  const auto d = pointMassCorner(theta, 0.0, qc);
  const core::LinearLagrangianSystem s(d);
  const auto corner = proofs_checks::cornerThrough(s, 0, 1, cornerVelocity(d, sp, qc), 0.5);
  BOOST_TEST_REQUIRE(corner.has_value());
  const auto jump = proofs_checks::cornerJump(s, *corner, kDeltas, 1.0,
                                              proofs_checks::Corollary1Options::tightSimulation());
  const double closed = sp * c * std::sqrt(2.0 * (1.0 - c));
  for (std::size_t k = 0; k < kDeltas.size(); ++k) {
    BOOST_TEST(std::abs(jump.distT[k] - closed) <= 10.0 * kDeltas[k] + 1e-9,
               "delta " << kDeltas[k] << ": " << jump.distT[k] << " vs " << closed);
  }
}

BOOST_AUTO_TEST_CASE(check_reports_the_corner_part) {
  // The check builds its own corner from the master's initial state (gamma = -(s, s), s the
  // figure corner_speed = |u0|_M) and reports the jump in its figures and message; the status
  // stays that of part (a).
  const double theta = std::numbers::pi / 4.0, c = std::cos(theta);
  const core::LinearLagrangianSystem s(pointMassCorner(theta, 1.0));
  proofs_checks::Corollary1Options o;
  o.t_end = 5.0;
  o.directions = 1;
  const auto r = proofs_checks::checkCorollary1(s, o);
  BOOST_TEST((r.status == proofs_checks::CheckStatus::Pass), r.message);
  BOOST_TEST(r.figures.at("corner_order_matters") == 1.0, r.message);
  BOOST_TEST(r.figures.at("corner_orders_as_built") == 1.0, r.message);
  BOOST_TEST(r.figures.at("corner_coupling") == c, boost::test_tools::tolerance(1e-12));
  const double sp = r.figures.at("corner_speed");
  BOOST_TEST(sp == 0.5, boost::test_tools::tolerance(1e-14));  // |(0.3, -0.4)|
  BOOST_TEST(r.figures.at("corner_dist_T_delta_1e-08") == 2.0 * sp * std::sqrt(2.0 * (1.0 - c)),
             boost::test_tools::tolerance(1e-6));
  BOOST_TEST(r.message.find("(c) corner") != std::string::npos);
}
