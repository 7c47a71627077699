// laws::BatchedImpact against applyImpactLaw (the LCP module's path): Newton and Poisson on
// closed sets of one and two contacts of random SPD Delassus matrices (3 contacts, so the open
// contact's coupling is not involved), random restitutions and pre-impact velocities of all
// sign patterns: the same impulses and post-impact velocities to round-off.
#define BOOST_TEST_MODULE laws.batched_impact
#include <boost/test/unit_test.hpp>

#include <random>

#include "impactkit/laws/batched_impact.hpp"
#include "impactkit/laws/impact_law.hpp"
#include "impactkit/laws/lcp.hpp"
#include "random_matrices.hpp"

using namespace impactkit;

BOOST_AUTO_TEST_CASE(agrees_with_apply_impact_law) {
  std::mt19937_64 rng(16);
  std::uniform_real_distribution<double> U(-1.0, 1.0), E(0.0, 1.0);
  double worst = 0.0;
  for (int trial = 0; trial < 300; ++trial) {
    const Eigen::MatrixXd G = test::randomSpd(3, rng, 0.2);
    for (const laws::ImpactLawKind kind :
         {laws::ImpactLawKind::Newton, laws::ImpactLawKind::Poisson}) {
      const laws::ImpactLaw law{kind, Eigen::Vector3d(E(rng), E(rng), E(rng))};
      for (const laws::ContactSet& J : {laws::ContactSet({0}), laws::ContactSet({2}),
                                        laws::ContactSet({0, 1}), laws::ContactSet({1, 2})}) {
        const laws::BatchedImpact kernel(law, G, J);
        const int k = J.size();
        constexpr int N = 16;
        Eigen::MatrixXd gamma_J(k, N), Lambda(k, N), gplus(k, N);
        Eigen::MatrixXd gamma(3, N);
        for (int n = 0; n < N; ++n) {
          for (int i = 0; i < 3; ++i) gamma(i, n) = U(rng);
          for (int a = 0; a < k; ++a) gamma_J(a, n) = gamma(J[a], n);
        }
        kernel.apply(gamma_J, Lambda, gplus);
        for (int n = 0; n < N; ++n) {
          const laws::ImpactOutcome ref = laws::applyImpactLaw(law, G, gamma.col(n), J);
          for (int a = 0; a < k; ++a) {
            const double scale = 1.0 + std::abs(ref.Lambda(J[a]));
            const double d = std::max(std::abs(Lambda(a, n) - ref.Lambda(J[a])),
                                      std::abs(gplus(a, n) - ref.gamma_plus(J[a])));
            worst = std::max(worst, d / scale);
            BOOST_TEST(d <= 1e-12 * scale, "trial " << trial << " " << J.toString() << " column "
                                                    << n << ": " << Lambda(a, n) << " vs "
                                                    << ref.Lambda(J[a]));
          }
        }
      }
    }
  }
  BOOST_TEST_MESSAGE("worst relative difference " << worst);
}

BOOST_AUTO_TEST_CASE(refuses_what_it_cannot_do) {
  const Eigen::Matrix3d G = Eigen::Matrix3d::Identity();
  const laws::ImpactLaw law{laws::ImpactLawKind::Poisson, Eigen::Vector3d::Constant(0.5)};
  BOOST_CHECK_THROW(laws::BatchedImpact(law, G, laws::ContactSet({0, 1, 2})),
                    std::invalid_argument);
  Eigen::Matrix3d bad = G;
  bad(0, 1) = bad(1, 0) = 2.0;  // G_JJ of {0, 1} indefinite
  BOOST_CHECK_THROW(laws::BatchedImpact(law, bad, laws::ContactSet({0, 1})), laws::LcpError);
  // Non-finite data give NaN in that column only.
  const laws::BatchedImpact kernel(law, G, laws::ContactSet({0, 1}));
  Eigen::MatrixXd g(2, 2), L(2, 2), gp(2, 2);
  g << -1.0, std::numeric_limits<double>::quiet_NaN(), -0.5, 0.0;
  kernel.apply(g, L, gp);
  BOOST_TEST(std::isfinite(L(0, 0)));
  BOOST_TEST(std::isnan(L(0, 1)));
}
