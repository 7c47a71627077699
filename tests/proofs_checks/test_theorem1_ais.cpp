#define BOOST_TEST_MODULE proofs_checks.theorem1_ais
#include <boost/test/unit_test.hpp>

#include "impactkit/core/examples/examples.hpp"
#include "impactkit/proofs_checks/theorem1_ais.hpp"

using namespace impactkit;

BOOST_AUTO_TEST_CASE(random_signals_are_of_class_k_and_consistent) {
  const auto log = proofs_checks::randomSwitchingSignal(2, 100.0, 3);
  const auto closes = log.countPerContact(core::EventKind::Close);
  const auto opens = log.countPerContact(core::EventKind::Open);
  for (int i = 0; i < 2; ++i) {
    BOOST_TEST(closes[static_cast<std::size_t>(i)] >= 3);  // switches on repeatedly ...
    BOOST_TEST(opens[static_cast<std::size_t>(i)] >=
               closes[static_cast<std::size_t>(i)] - 1);  // ... and opens again
  }
  // chi is 0 somewhere in every window of 15 s (class K with Delta t > 0): sample it.
  for (double t0 = 0.0; t0 < 85.0; t0 += 5.0) {
    for (int i = 0; i < 2; ++i) {
      bool open_somewhere = false;
      for (double t = t0; t < t0 + 15.0; t += 0.05)
        open_somewhere = open_somewhere || !log.chi(i, t);
      BOOST_TEST(open_somewhere, "contact " << i << " window at " << t0);
    }
  }
}

BOOST_AUTO_TEST_CASE(double_mass_passes_with_its_contrast) {
  core::DoubleMassParameters p;
  p.c1 = p.c2 = 0.5;  // faster decay keeps the test short
  const core::LinearLagrangianSystem s(core::doubleMassExample(p));
  proofs_checks::Theorem1Options o;
  o.pairs = 2;
  o.t_end = 120.0;
  const auto r = proofs_checks::checkTheorem1(s, o);
  BOOST_TEST((r.status == proofs_checks::CheckStatus::Pass), r.message);
  BOOST_TEST(r.figures.at("max_V_end_over_V0") < 1e-3);
  // stalled: V's decay over the second half is an order of magnitude slower than under K^m signals
  BOOST_TEST(r.figures.at("held_late_decay_rate") < 0.1 * r.figures.at("min_observed_decay_rate"));
  BOOST_TEST(r.figures.at("held_velocity_over_offset") < 1e-2);
}

BOOST_AUTO_TEST_CASE(non_monotone_coupled_law_fails_in_a_long_run) {
  // Strongly coupled contacts (normalised coupling 0.8) with very different Poisson coefficients:
  // the impact map is not monotone, V can grow at impacts, and the check must not pass.
  core::SystemDescription d;
  d.name = "coupled";
  d.M = Eigen::Matrix2d::Identity();
  d.C = 0.05 * Eigen::Matrix2d::Identity();
  d.K = Eigen::Matrix2d::Identity();
  // W with G = W^T W = [[1, 0.8], [0.8, 1]].
  d.W.resize(2, 2);
  d.W << 1.0, 0.8, 0.0, 0.6;
  d.g_r = Eigen::Vector2d::Zero();
  d.forcing = core::HarmonicSignal(2);
  d.gap_offset = core::HarmonicSignal(2);
  d.impact_law = {laws::ImpactLawKind::Poisson, Eigen::Vector2d(0.9, 0.1)};
  const core::LinearLagrangianSystem s(d);
  proofs_checks::Theorem1Options o;
  o.pairs = 6;
  o.t_end = 60.0;
  o.spread = 2.0;
  const auto r = proofs_checks::checkTheorem1(s, o);
  BOOST_TEST_MESSAGE(r.message);
  BOOST_TEST(r.figures.at("max_relative_V_increase") > o.increase_tolerance, r.message);
  BOOST_TEST((r.status == proofs_checks::CheckStatus::Fail));
}
