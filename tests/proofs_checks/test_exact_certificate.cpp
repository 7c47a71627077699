// The exact certificate against closed forms derived by hand, against the LCP solver of the laws
// (a second algorithm), and against Proposition 1's prediction for L_Z.
#define BOOST_TEST_MODULE proofs_checks.exact_certificate
#include <boost/test/unit_test.hpp>

#include <Eigen/Cholesky>
#include <Eigen/SVD>
#include <random>

#include "certification_fixtures.hpp"
#include "impactkit/laws/impact_law.hpp"
#include "impactkit/laws/impact_map.hpp"
#include "impactkit/proofs_checks/exact_certificate.hpp"
#include "random_matrices.hpp"

namespace pc = impactkit::proofs_checks;
namespace laws = impactkit::laws;
using Eigen::MatrixXd;
using Eigen::VectorXd;
using pc::test::coupled;
using pc::test::kDomains;
using pc::test::kKinds;
using pc::test::problem;
using pc::test::realisingW;

namespace {

// A A^T + 0.2 I, A uniform in [-1, 1] (tests/support/random_matrices.hpp).
using impactkit::test::randomSpd;

}  // namespace

// One contact, G = w^2/m: both laws give gamma+ = -eps gamma- for gamma- < 0 and gamma+ = gamma-
// for gamma- >= 0. Switched domain (both pieces): L_S = max(1, eps) = 1. Geometric domain (only
// the impacting piece): L_S = eps. L_Z = L_S for f = m = 1 and max(1, L_S) = 1 for f = 2 > m.
BOOST_AUTO_TEST_CASE(one_contact_closed_forms) {
  const MatrixXd M1 = (MatrixXd(1, 1) << 2.5).finished();
  const MatrixXd W1 = (MatrixXd(1, 1) << 0.7).finished();
  const MatrixXd M2 = (MatrixXd(2, 2) << 2.0, 0.3, 0.3, 1.0).finished();
  const MatrixXd W2 = (MatrixXd(2, 1) << 1.0, -0.4).finished();
  for (auto kind : kKinds) {
    for (double e : {0.0, 0.3, 0.8, 1.0}) {
      const VectorXd eps = VectorXd::Constant(1, e);
      for (auto domain : kDomains) {
        const double expected_S = domain == pc::CertificationDomain::Switched ? 1.0 : e;
        const auto c1 = pc::certifyExactly(problem(M1, W1, kind, eps, domain));
        BOOST_TEST(c1.L_S == expected_S, boost::test_tools::tolerance(1e-12));
        BOOST_TEST(c1.L_Z == expected_S, boost::test_tools::tolerance(1e-12));
        BOOST_TEST(c1.monotone);
        BOOST_TEST(c1.proposition1_holds);
        const auto c2 = pc::certifyExactly(problem(M2, W2, kind, eps, domain));
        BOOST_TEST(c2.L_S == expected_S, boost::test_tools::tolerance(1e-12));
        BOOST_TEST(c2.L_Z == 1.0, boost::test_tools::tolerance(1e-12));
        if (kind == laws::ImpactLawKind::Newton) {
          // Newton pieces: A = {} (gamma >= 0) and A = {0} (gamma <= 0); geometric keeps one.
          BOOST_TEST(c1.pieces.size() == (domain == pc::CertificationDomain::Switched ? 2u : 1u));
        }
      }
    }
  }
}

// Diagonal G: the contacts decouple, each piece is diag(1 or -eps_i). Switched: L_S = 1
// (the no-impulse piece is the identity); geometric: L_S = max_i eps_i.
BOOST_AUTO_TEST_CASE(diagonal_delassus_any_restitution) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int m = 1; m <= 4; ++m) {
    VectorXd eps(m), mass(m);
    for (int i = 0; i < m; ++i) {
      eps(i) = u(rng);
      mass(i) = 0.5 + u(rng);
    }
    const MatrixXd M = mass.asDiagonal();
    for (auto kind : kKinds) {
      for (auto domain : kDomains) {
        const auto c = pc::certifyExactly(problem(M, MatrixXd::Identity(m, m), kind, eps, domain));
        const double expected = domain == pc::CertificationDomain::Switched ? 1.0 : eps.maxCoeff();
        BOOST_TEST(c.L_S == expected, boost::test_tools::tolerance(1e-12));
        BOOST_TEST(c.monotone);
        BOOST_TEST(c.proposition1_holds);
      }
    }
  }
}

// Newton on all of R^m with J = all (m = 2): the pieces are A = {} (I), A = {i}
// (I - (1 + eps_i) Pi_i with Pi_i the G^-1-orthogonal projector onto G e_i: norm max(1, eps_i) = 1)
// and A = {0, 1} (S = -E). Hence L_S = max(1, ||L^-1 E L||_2), G = L L^T.
BOOST_AUTO_TEST_CASE(newton_two_contacts_closed_form) {
  for (double c : {0.0, 0.3, 0.8, -0.6}) {
    const MatrixXd G = coupled(c);
    const Eigen::LLT<MatrixXd> llt(G);
    for (const auto& eps :
         {VectorXd(VectorXd::Constant(2, 0.5)), VectorXd((VectorXd(2) << 0.9, 0.1).finished()),
          VectorXd((VectorXd(2) << 0.2, 0.0).finished())}) {
      const MatrixXd L = llt.matrixL();
      const MatrixXd N = L.triangularView<Eigen::Lower>().solve(MatrixXd(eps.asDiagonal()) * L);
      const double expected = std::max(1.0, Eigen::JacobiSVD<MatrixXd>(N).singularValues()(0));
      const auto cert = pc::certifyExactly(problem(MatrixXd::Identity(2, 2), realisingW(G),
                                                   laws::ImpactLawKind::Newton, eps,
                                                   pc::CertificationDomain::Switched));
      BOOST_TEST(cert.L_S == expected, boost::test_tools::tolerance(1e-12));
      BOOST_TEST(cert.pieces.size() == 4u);  // every LCP cone is full-dimensional (P-matrix)
    }
  }
}

// Every full-dimensional piece's S_P and K_P reproduce the LCP-based law at its interior point
// and at nearby points: the enumeration agrees with the solver (a second algorithm).
BOOST_AUTO_TEST_CASE(pieces_agree_with_the_laws) {
  std::mt19937_64 rng(11);
  for (int m = 1; m <= 3; ++m) {
    const MatrixXd M = randomSpd(m + 1, rng, 0.2);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    const MatrixXd W = MatrixXd::NullaryExpr(m + 1, m, [&] { return u(rng); });
    VectorXd eps(m);
    for (int i = 0; i < m; ++i) eps(i) = 0.5 + 0.5 * u(rng);
    // Edge coefficients 0 and 1 make LCPs degenerate on whole pieces (zero region rows).
    VectorXd edge(m);
    for (int i = 0; i < m; ++i) edge(i) = i % 2 == 0 ? 0.0 : 1.0;
    for (const auto& e : {eps, edge})
      for (auto kind : kKinds) {
        for (auto domain : kDomains) {
          const auto p = problem(M, W, kind, e, domain);
          const auto cert = pc::certifyExactly(p);
          for (const auto& piece : cert.pieces) {
            const VectorXd x = piece.interior_point;
            const auto out = laws::applyImpactLaw(p.law(), p.G(), x, piece.key.closed);
            BOOST_TEST((piece.S * x - out.gamma_plus).norm() <= 1e-10 * (1.0 + x.norm()));
            BOOST_TEST((piece.K * x - out.Lambda).norm() <= 1e-10 * (1.0 + out.Lambda.norm()));
          }
        }
      }
  }
}

// The paper (after Definition 3): equal restitution coefficients give a maximal monotone law,
// for any coupling. Random coupled G, m = 2..4, both laws and domains.
BOOST_AUTO_TEST_CASE(equal_restitution_is_monotone) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int m = 2; m <= 4; ++m) {
    for (int trial = 0; trial < 3; ++trial) {
      const MatrixXd G = randomSpd(m, rng, 0.2);
      const double e = u(rng);
      for (auto kind : kKinds) {
        for (auto domain : kDomains) {
          const auto cert = pc::certifyExactly(problem(MatrixXd::Identity(m, m), realisingW(G),
                                                       kind, VectorXd::Constant(m, e), domain));
          BOOST_TEST(cert.monotone, "m=" << m << " e=" << e << " L_S=" << cert.L_S);
          BOOST_TEST(cert.proposition1_holds);
        }
      }
    }
  }
}

// Normalised coupling 0.8 and eps = (0.9, 0.1): not monotone for either law on the switched
// domain; the counterexample's product (eq. 23) is recomputed here from laws::applyImpactLaw.
BOOST_AUTO_TEST_CASE(strongly_coupled_different_restitution_is_not_monotone) {
  const MatrixXd G = coupled(0.8);
  const VectorXd eps = (VectorXd(2) << 0.9, 0.1).finished();
  for (auto kind : kKinds) {
    const auto p = problem(MatrixXd::Identity(2, 2), realisingW(G), kind, eps,
                           pc::CertificationDomain::Switched);
    const auto cert = pc::certifyExactly(p);
    BOOST_TEST(!cert.monotone);
    BOOST_TEST(cert.L_S > 1.0);
    BOOST_REQUIRE(cert.counterexample.has_value());
    const auto& ce = *cert.counterexample;
    const laws::ImpactLaw law{kind, eps};
    const auto o1 = laws::applyImpactLaw(law, G, ce.gamma1_minus, laws::ContactSet::all(2));
    const auto o2 = laws::applyImpactLaw(law, G, ce.gamma2_minus, laws::ContactSet::all(2));
    const VectorXd bar1 = 0.5 * (o1.gamma_plus + ce.gamma1_minus);
    const VectorXd bar2 = 0.5 * (o2.gamma_plus + ce.gamma2_minus);
    const double product = (o1.Lambda - o2.Lambda).dot(bar1 - bar2);
    BOOST_TEST(product > 0.0);
    // Inside one piece the pair attains the piece norm: ratio = L_S.
    BOOST_TEST(ce.ratio == cert.L_S, boost::test_tools::tolerance(1e-6));
  }
}

// L_Z against Proposition 1: max(1, L_S) for f > m, L_S for f = m, on monotone and
// non-monotone laws.
BOOST_AUTO_TEST_CASE(lz_versus_ls) {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int f : {2, 4}) {
    const MatrixXd M = randomSpd(f, rng, 0.2);
    const MatrixXd W = f == 2 ? realisingW(coupled(0.8)) * 1.3
                              : MatrixXd(MatrixXd::NullaryExpr(f, 2, [&] { return u(rng); }));
    for (auto kind : kKinds) {
      for (auto domain : kDomains) {
        for (const auto& eps : {VectorXd((VectorXd(2) << 0.9, 0.1).finished()),
                                VectorXd((VectorXd(2) << 0.3, 0.3).finished())}) {
          const auto cert = pc::certifyExactly(problem(M, W, kind, eps, domain));
          const double predicted = f > 2 ? std::max(1.0, cert.L_S) : cert.L_S;
          BOOST_TEST(cert.L_Z == predicted, boost::test_tools::tolerance(1e-9));
          BOOST_TEST(cert.proposition1_holds);
        }
      }
    }
  }
}

// --all-subsets: the constants are the maxima over the closed sets certified one by one.
BOOST_AUTO_TEST_CASE(all_subsets_is_the_maximum_over_closed_sets) {
  std::mt19937_64 rng(13);
  const MatrixXd G = randomSpd(3, rng, 0.2);
  const VectorXd eps = (VectorXd(3) << 0.9, 0.1, 0.5).finished();
  const auto sets = pc::CertificationProblem::allNonemptySubsets(3);
  BOOST_TEST(sets.size() == 7u);
  for (auto kind : kKinds) {
    const pc::CertificationProblem all(MatrixXd::Identity(3, 3), realisingW(G),
                                       laws::ImpactLaw{kind, eps},
                                       pc::CertificationDomain::Switched, sets);
    double L = 0.0;
    for (const auto& J : sets) {
      const pc::CertificationProblem one(MatrixXd::Identity(3, 3), realisingW(G),
                                         laws::ImpactLaw{kind, eps},
                                         pc::CertificationDomain::Switched, {J});
      L = std::max(L, pc::certifyExactly(one).L_S);
    }
    BOOST_TEST(pc::certifyExactly(all).L_S == L, boost::test_tools::tolerance(1e-14));
  }
}
