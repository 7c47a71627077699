/// \file
/// \brief Tests of the impact map in dual variables (eqs. 15-17) and of the velocity maps
/// S (eq. 19) and Z (eq. 20): the dual point by hand, S and Z consistent through W^T, the impact
/// equation (3), energies against second computations, and Proposition 1's non-expansivity.
#define BOOST_TEST_MODULE laws.impact_map
#include <boost/test/unit_test.hpp>

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <cmath>
#include <random>
#include <stdexcept>

#include "impactkit/laws/impact_map.hpp"
#include "random_matrices.hpp"

namespace laws = impactkit::laws;
namespace tt = boost::test_tools;

namespace {

using impactkit::test::randomMatrix;
using impactkit::test::randomSpd;

// Round-off allowance relative to the quantities compared; the random matrices below have
// condition numbers below ~50.
constexpr double kRoundOff = 1e-11;

// W with a well-conditioned full column rank: identity rows on top plus a random perturbation.
Eigen::MatrixXd randomW(int f, int m, std::mt19937& rng) {
  Eigen::MatrixXd W = 0.3 * randomMatrix(f, m, rng);
  W.topRows(m) += Eigen::MatrixXd::Identity(m, m);
  return W;
}

Eigen::VectorXd randomVector(int n, std::mt19937& rng) {
  return randomMatrix(n, 1, rng);
}

laws::ContactSet randomClosedSet(int m, std::mt19937& rng) {
  std::bernoulli_distribution closed(0.75);
  std::vector<bool> mask(static_cast<std::size_t>(m));
  for (int i = 0; i < m; ++i) mask[static_cast<std::size_t>(i)] = closed(rng);
  return laws::ContactSet::fromMask(mask);
}

}  // namespace

BOOST_AUTO_TEST_CASE(dual_point_by_hand) {
  // gamma- = (-1, -1), gamma+ = (1/2, 0), Lambda = (4/3, 1/3) (the coupled Newton case of
  // test_impact_law): gamma_bar = (gamma+ + gamma-) / 2 = (-1/4, -1/2) (eq. 16).
  laws::ImpactOutcome out;
  out.gamma_plus = Eigen::Vector2d(0.5, 0.0);
  out.Lambda = Eigen::Vector2d(4.0 / 3, 1.0 / 3);
  const auto d = laws::dualPoint(Eigen::Vector2d(-1, -1), out);
  BOOST_TEST(d.gamma_bar(0) == -0.25);
  BOOST_TEST(d.gamma_bar(1) == -0.5);
  BOOST_TEST(d.Lambda(0) == 4.0 / 3);
  BOOST_TEST(d.Lambda(1) == 1.0 / 3);
}

BOOST_AUTO_TEST_CASE(constraint_kinetic_energy_by_second_method) {
  // 1/2 g^T G^-1 g from the Cholesky factor vs an LDL^T solve, and |x|_{G^-1} = sqrt(2 T).
  std::mt19937 rng(201);
  for (int trial = 0; trial < 300; ++trial) {
    const int m = 1 + trial % 8;
    const Eigen::MatrixXd G = randomSpd(m, rng);
    const Eigen::VectorXd g = randomVector(m, rng);
    const double direct = 0.5 * g.dot(G.ldlt().solve(g));
    const double T = laws::constraintKineticEnergy(Eigen::LLT<Eigen::MatrixXd>(G), g);
    BOOST_TEST(T == direct, tt::tolerance(kRoundOff));
    const laws::ConstraintVelocityMap S(
        G, {laws::ImpactLawKind::Poisson, Eigen::VectorXd::Constant(m, 0.5)},
        laws::ContactSet::all(m));
    BOOST_TEST(S.normGInverse(g) == std::sqrt(2.0 * direct), tt::tolerance(kRoundOff));
  }
}

BOOST_AUTO_TEST_CASE(delassus_matrix_by_second_method) {
  // Diagonal M: G = W^T diag(1 / M_ii) W entry by entry; general M: W^T (M^-1 W) by LDL^T.
  std::mt19937 rng(202);
  for (int trial = 0; trial < 100; ++trial) {
    const int m = 1 + trial % 4;
    const int f = m + trial % 3;
    const Eigen::MatrixXd W = randomW(f, m, rng);
    Eigen::VectorXd d = randomVector(f, rng).cwiseAbs().array() + 0.5;
    const Eigen::MatrixXd Gd = laws::delassusMatrix(d.asDiagonal().toDenseMatrix(), W);
    for (int i = 0; i < m; ++i) {
      for (int j = 0; j < m; ++j) {
        double s = 0.0;
        for (int r = 0; r < f; ++r) s += W(r, i) * W(r, j) / d(r);
        BOOST_TEST(Gd(i, j) == s, tt::tolerance(kRoundOff));
      }
    }
    const Eigen::MatrixXd M = randomSpd(f, rng);
    const Eigen::MatrixXd G = laws::delassusMatrix(M, W);
    BOOST_TEST(G.isApprox(W.transpose() * M.ldlt().solve(W), kRoundOff));
  }
  BOOST_CHECK_THROW(
      (void)laws::delassusMatrix(-Eigen::Matrix2d::Identity(), Eigen::Matrix2d::Identity()),
      std::invalid_argument);
}

BOOST_AUTO_TEST_CASE(S_and_Z_are_consistent) {
  // W^T Z(u) = S(W^T u), and Z satisfies the impact equation M (u+ - u-) = W Lambda (eq. 3).
  std::mt19937 rng(203);
  for (int trial = 0; trial < 400; ++trial) {
    const int m = 1 + trial % 5;
    const int f = m + trial % 4;
    const Eigen::MatrixXd M = randomSpd(f, rng);
    const Eigen::MatrixXd W = randomW(f, m, rng);
    const auto kind = trial % 2 ? laws::ImpactLawKind::Newton : laws::ImpactLawKind::Poisson;
    const laws::ImpactLaw law{kind, (randomVector(m, rng).cwiseAbs())};
    const laws::ContactSet J = randomClosedSet(m, rng);
    const laws::GeneralizedVelocityMap Z(M, W, law, J);
    const laws::ConstraintVelocityMap S(laws::delassusMatrix(M, W), law, J);
    const Eigen::VectorXd u = randomVector(f, rng);
    const Eigen::VectorXd u_plus = Z(u);
    const Eigen::VectorXd gamma_plus = S(W.transpose() * u);
    BOOST_TEST((W.transpose() * u_plus).isApprox(gamma_plus, kRoundOff));
    // Impact equation, with Lambda from the workspace form of Z.
    Eigen::VectorXd u2;
    laws::ImpactOutcome out;
    laws::ImpactWorkspace ws;
    Z.apply(u, u2, out, ws);
    BOOST_TEST((u2 - u_plus).lpNorm<Eigen::Infinity>() == 0.0);
    BOOST_TEST((M * (u2 - u) - W * out.Lambda).lpNorm<Eigen::Infinity>() <=
               kRoundOff * std::max(1.0, out.Lambda.lpNorm<Eigen::Infinity>()));
    // Kinetic energies: |u|_M^2 / 2 by the map vs by the definition; the constraint-space part
    // 1/2 gamma^T G^-1 gamma never exceeds it (an M-orthogonal projection), and equals it when
    // f = m (W invertible, G^-1 = W^-1 M W^-T).
    const double Tu = 0.5 * u_plus.dot(M * u_plus);
    BOOST_TEST(0.5 * Z.normM(u_plus) * Z.normM(u_plus) == Tu, tt::tolerance(kRoundOff));
    const double Tc = laws::constraintKineticEnergy(S.delassusFactor(), W.transpose() * u_plus);
    if (f == m) {
      BOOST_TEST(Tc == Tu, tt::tolerance(kRoundOff));
    } else {
      BOOST_TEST(Tc <= Tu * (1.0 + kRoundOff));
    }
  }
}

BOOST_AUTO_TEST_CASE(proposition1_non_expansive_for_a_global_coefficient) {
  // Section 5: both laws are maximal monotone for a global restitution coefficient, so by
  // Proposition 1 S is non-expansive in the G^-1 metric (eq. 19) and Z in the M metric (eq. 20),
  // for pairs with the same closed set, and pre-impact velocities of either sign.
  std::mt19937 rng(204);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (int trial = 0; trial < 1000; ++trial) {
    const int m = 1 + trial % 5;
    const int f = m + trial % 3;
    const Eigen::MatrixXd M = randomSpd(f, rng);
    const Eigen::MatrixXd W = randomW(f, m, rng);
    const auto kind = trial % 2 ? laws::ImpactLawKind::Newton : laws::ImpactLawKind::Poisson;
    const laws::ImpactLaw law{kind, Eigen::VectorXd::Constant(m, unit(rng))};
    const laws::ContactSet J = randomClosedSet(m, rng);
    const laws::GeneralizedVelocityMap Z(M, W, law, J);
    const auto& S = Z.constraintMap();
    const Eigen::VectorXd u1 = randomVector(f, rng);
    const Eigen::VectorXd u2 = randomVector(f, rng);
    const double before = Z.normM(u1 - u2);
    BOOST_TEST(Z.normM(Z(u1) - Z(u2)) <= before * (1.0 + kRoundOff) + kRoundOff);
    const Eigen::VectorXd g1 = W.transpose() * u1;
    const Eigen::VectorXd g2 = W.transpose() * u2;
    BOOST_TEST(S.normGInverse(S(g1) - S(g2)) <=
               S.normGInverse(g1 - g2) * (1.0 + kRoundOff) + kRoundOff);
  }
}

BOOST_AUTO_TEST_CASE(constructor_errors) {
  const laws::ImpactLaw law{laws::ImpactLawKind::Poisson, Eigen::Vector2d(0.5, 0.5)};
  Eigen::Matrix2d indefinite;
  indefinite << 1, 2, 2, 1;
  BOOST_CHECK_THROW(laws::ConstraintVelocityMap(indefinite, law, {0}), std::invalid_argument);
  BOOST_CHECK_THROW(laws::ConstraintVelocityMap(Eigen::Matrix2d::Identity(), law, {0, 2}),
                    std::invalid_argument);
  BOOST_CHECK_THROW(laws::ConstraintVelocityMap(Eigen::Matrix3d::Identity(), law, {0}),
                    std::invalid_argument);  // 2 coefficients for 3 contacts
}
