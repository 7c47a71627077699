/// \file
/// \brief Tests of the linear pieces of S (linear_pieces.hpp) against the one-contact laws derived
/// by hand (Newton: S = -e on gamma- < 0, S = 1 on gamma- > 0; Poisson the same through a
/// compression and an expansion phase), against the impact laws themselves (a second algorithm:
/// on every random gamma- strictly inside a piece's region, S_P gamma- and K_P gamma- are the
/// law's gamma+ and Lambda), the affine dependence on the restitution, the key enumeration and
/// the errors.
#define BOOST_TEST_MODULE proofs_checks.linear_pieces
#include <boost/test/unit_test.hpp>

#include <Eigen/Core>
#include <random>
#include <stdexcept>
#include <vector>

#include "impactkit/laws/impact_law.hpp"
#include "impactkit/proofs_checks/linear_pieces.hpp"
#include "matrix_compare.hpp"
#include "random_matrices.hpp"

namespace pc = impactkit::proofs_checks;
namespace laws = impactkit::laws;
using Eigen::MatrixXd;
using Eigen::VectorXd;

namespace {

constexpr double kRoundOff = 1e-12;
const auto kNewton = laws::ImpactLawKind::Newton;
const auto kPoisson = laws::ImpactLawKind::Poisson;

MatrixXd scalar(double x) {
  return MatrixXd::Constant(1, 1, x);
}

}  // namespace

// One contact, G = g, restitution e. Newton (eq. 12): Lambda = -(1 + e) gamma- / g on A = {0}
// (region Lambda >= 0: -(1 + e) gamma- >= 0 once scaled by G_00), gamma+ = -e gamma-; nothing on
// A = {} (region xi = (1 + e) gamma- >= 0), gamma+ = gamma-.
BOOST_AUTO_TEST_CASE(newton_one_contact_by_hand) {
  const double g = 2.5;
  const double e = 0.4;
  const laws::ImpactLaw law{kNewton, VectorXd::Constant(1, e)};
  const laws::ContactSet J{0};
  const auto active = pc::buildPiece(scalar(g), law, pc::CertificationDomain::Switched,
                                     {J, laws::ContactSet{0}, {}});
  IMPACTKIT_EXPECT_APPROX(active.K, scalar(-(1.0 + e) / g), kRoundOff);
  IMPACTKIT_EXPECT_APPROX(active.S, scalar(-e), kRoundOff);
  IMPACTKIT_EXPECT_APPROX(active.region, scalar(-(1.0 + e)), kRoundOff);
  const auto free = pc::buildPiece(scalar(g), law, pc::CertificationDomain::Switched, {J, {}, {}});
  IMPACTKIT_EXPECT_APPROX(free.K, scalar(0.0), kRoundOff);
  IMPACTKIT_EXPECT_APPROX(free.S, scalar(1.0), kRoundOff);
  IMPACTKIT_EXPECT_APPROX(free.region, scalar(1.0 + e), kRoundOff);
  // The geometric domain appends -gamma-_0 >= 0.
  const auto geometric = pc::buildPiece(scalar(g), law, pc::CertificationDomain::Geometric,
                                        {J, laws::ContactSet{0}, {}});
  IMPACTKIT_EXPECT_APPROX(geometric.region, (MatrixXd(2, 1) << -(1.0 + e), -1.0).finished(),
                          kRoundOff);
}

// One contact, Poisson (eqs. 13-14): compression C = {0} gives Lambda^C = -gamma-/g, gamma^C = 0;
// the expansion sees q = g e Lambda^C = -e gamma- >= 0, so X = {}: Lambda^E = e Lambda^C,
// gamma+ = -e gamma-, Lambda = -(1 + e) gamma- / g. Region: g Lambda^C = -gamma- >= 0 and
// gamma+ = -e gamma- >= 0.
BOOST_AUTO_TEST_CASE(poisson_one_contact_by_hand) {
  const double g = 0.8;
  const double e = 0.7;
  const laws::ImpactLaw law{kPoisson, VectorXd::Constant(1, e)};
  const laws::ContactSet J{0};
  const auto piece = pc::buildPiece(scalar(g), law, pc::CertificationDomain::Switched,
                                    {J, laws::ContactSet{0}, {}});
  IMPACTKIT_EXPECT_APPROX(piece.K, scalar(-(1.0 + e) / g), kRoundOff);
  IMPACTKIT_EXPECT_APPROX(piece.S, scalar(-e), kRoundOff);
  IMPACTKIT_EXPECT_APPROX(piece.region, (MatrixXd(2, 1) << -1.0, -e).finished(), kRoundOff);
  IMPACTKIT_EXPECT_APPROX(
      pc::compressionRegion(scalar(g), pc::CertificationDomain::Switched, J, laws::ContactSet{0}),
      scalar(-1.0), kRoundOff);
  // No compression: gamma^C = gamma- >= 0, no expansion either, S = 1.
  const auto free = pc::buildPiece(scalar(g), law, pc::CertificationDomain::Switched, {J, {}, {}});
  IMPACTKIT_EXPECT_APPROX(free.S, scalar(1.0), kRoundOff);
  IMPACTKIT_EXPECT_APPROX(free.K, scalar(0.0), kRoundOff);
  IMPACTKIT_EXPECT_APPROX(free.region, (MatrixXd(2, 1) << 1.0, 1.0).finished(), kRoundOff);
}

// A second algorithm: the impact laws solve their LCPs directly. Every random gamma- that lies
// strictly inside a piece's region must be mapped by S_P and K_P exactly as the law maps it, and
// (generically) some piece must contain it.
BOOST_AUTO_TEST_CASE(pieces_reproduce_the_impact_laws) {
  std::mt19937 rng(2024);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  int matched = 0;
  for (int trial = 0; trial < 60; ++trial) {
    const int m = 1 + trial % 3;
    const MatrixXd G = impactkit::test::randomSpd(m, rng);
    VectorXd e(m);
    for (int i = 0; i < m; ++i) e(i) = 0.5 * (u(rng) + 1.0);
    const laws::ContactSet J = laws::ContactSet::all(m);
    for (auto kind : {kNewton, kPoisson}) {
      const laws::ImpactLaw law{kind, e};
      std::vector<pc::LinearPiece> pieces;
      for (const auto& key : pc::enumeratePieceKeys(kind, J)) {
        pieces.push_back(pc::buildPiece(G, law, pc::CertificationDomain::Switched, key));
      }
      for (int sample = 0; sample < 20; ++sample) {
        VectorXd gm(m);
        for (int i = 0; i < m; ++i) gm(i) = u(rng);
        const auto out = laws::applyImpactLaw(law, G, gm, J);
        int inside = 0;
        for (const auto& p : pieces) {
          if (p.region.rows() > 0 && (p.region * gm).minCoeff() <= 1e-9) continue;
          ++inside;
          IMPACTKIT_EXPECT_APPROX(p.S * gm, out.gamma_plus, 1e-10);
          IMPACTKIT_EXPECT_APPROX(p.K * gm, out.Lambda, 1e-10);
        }
        BOOST_TEST(inside <= 1, "pieces overlap at trial " << trial);
        matched += inside;
      }
    }
  }
  BOOST_TEST(matched >= 2000);  // 2400 samples; a few may fall within 1e-9 of a boundary
}

// S_P is affine in the restitution vector: S0 + sum_i eps_i S_i is the piece built at eps.
BOOST_AUTO_TEST_CASE(affine_piece_map_matches_direct_build) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int m = 1; m <= 3; ++m) {
    const MatrixXd G = impactkit::test::randomSpd(m, rng);
    VectorXd e(m);
    for (int i = 0; i < m; ++i) e(i) = u(rng);
    for (auto kind : {kNewton, kPoisson}) {
      for (const auto& key : pc::enumeratePieceKeys(kind, laws::ContactSet::all(m))) {
        const auto map = pc::affinePieceMap(G, kind, key);
        BOOST_TEST_REQUIRE(map.S_eps.size() == static_cast<std::size_t>(m));
        MatrixXd S = map.S0;
        for (int i = 0; i < m; ++i) S += e(i) * map.S_eps[static_cast<std::size_t>(i)];
        const auto direct =
            pc::buildPiece(G, laws::ImpactLaw{kind, e}, pc::CertificationDomain::Switched, key);
        IMPACTKIT_EXPECT_APPROX(S, direct.S, 1e-12);
      }
    }
  }
}

BOOST_AUTO_TEST_CASE(keys_and_subsets_are_enumerated_in_mask_order) {
  const laws::ContactSet J{1, 3};
  const auto subsets = pc::enumerateSubsets(J);
  BOOST_TEST_REQUIRE(subsets.size() == 4U);
  BOOST_TEST((subsets[0] == laws::ContactSet{}));
  BOOST_TEST((subsets[1] == laws::ContactSet{1}));
  BOOST_TEST((subsets[2] == laws::ContactSet{3}));
  BOOST_TEST((subsets[3] == laws::ContactSet{1, 3}));
  BOOST_TEST(pc::enumeratePieceKeys(kNewton, J).size() == 4U);
  const auto poisson = pc::enumeratePieceKeys(kPoisson, J);
  BOOST_TEST(poisson.size() == 16U);
  BOOST_TEST(poisson[1].label(kPoisson) == "J=" + J.toString() +
                                               " C=" + laws::ContactSet{}.toString() +
                                               " X=" + laws::ContactSet{1}.toString());
  BOOST_TEST(pc::enumeratePieceKeys(kNewton, J)[3].label(kNewton) ==
             "J=" + J.toString() + " A=" + J.toString());
}

BOOST_AUTO_TEST_CASE(invalid_pieces_are_refused) {
  const MatrixXd G = MatrixXd::Identity(2, 2);
  const laws::ImpactLaw law{kNewton, VectorXd::Constant(2, 0.5)};
  BOOST_CHECK_THROW((void)pc::buildPiece(G, law, pc::CertificationDomain::Switched,
                                         {laws::ContactSet{0}, laws::ContactSet{1}, {}}),
                    std::invalid_argument);
  BOOST_CHECK_THROW(
      (void)pc::buildPiece(G, laws::ImpactLaw{kNewton, VectorXd::Constant(3, 0.5)},
                           pc::CertificationDomain::Switched, {laws::ContactSet{0}, {}, {}}),
      std::invalid_argument);
}
