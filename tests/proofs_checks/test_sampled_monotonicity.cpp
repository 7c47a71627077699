// The sampled checks against the exact certificate (an independent method): never above it,
// approaching it as the number of pairs grows; the eq. 23 / eq. 19 identity of Proposition 1's
// proof on every reported pair; reproducibility; Remark 2 (dissipative but not monotone).
#define BOOST_TEST_MODULE proofs_checks.sampled_monotonicity
#include <boost/test/unit_test.hpp>

#include <Eigen/Cholesky>
#include <random>

#include "certification_fixtures.hpp"
#include "impactkit/laws/impact_map.hpp"
#include "impactkit/proofs_checks/certification.hpp"
#include "impactkit/proofs_checks/exact_certificate.hpp"
#include "impactkit/proofs_checks/sampled_monotonicity.hpp"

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

pc::SampledResult sample(const pc::CertificationProblem& p, int n, std::uint64_t seed = 1) {
  pc::SampledOptions o;
  o.samples = n;
  o.seed = seed;
  return pc::sampleMonotonicity(p, o);
}

}  // namespace

BOOST_AUTO_TEST_CASE(sampled_never_exceeds_exact_and_approaches_it) {
  const VectorXd eps = (VectorXd(2) << 0.9, 0.1).finished();
  const MatrixXd M = (MatrixXd(3, 3) << 2, 0.3, 0, 0.3, 1, 0.2, 0, 0.2, 1.5).finished();
  const MatrixXd W = (MatrixXd(3, 2) << 1, 0.5, 0.2, 1, -0.3, 0.4).finished();
  for (auto kind : kKinds) {
    for (auto domain : kDomains) {
      for (const auto& p :
           {problem(MatrixXd::Identity(2, 2), realisingW(coupled(0.8)), kind, eps, domain),
            problem(M, W, kind, eps, domain)}) {
        const auto exact = pc::certifyExactly(p);
        const auto coarse = sample(p, 200);
        const auto fine = sample(p, 40000);
        for (const auto* s : {&coarse, &fine}) {
          BOOST_TEST(s->max_ratio_S <= exact.L_S * (1.0 + 1e-9));
          BOOST_TEST(s->max_ratio_Z <= exact.L_Z * (1.0 + 1e-9));
        }
        BOOST_TEST(exact.L_S - fine.max_ratio_S <= exact.L_S - coarse.max_ratio_S + 1e-12);
        // Nearby pairs inside the worst piece measure its norm up to O(angle^2).
        BOOST_TEST(exact.L_S - fine.max_ratio_S <= 1e-3 * exact.L_S);
      }
    }
  }
}

BOOST_AUTO_TEST_CASE(identity_of_proposition_1_on_the_reported_pairs) {
  const auto p =
      problem(MatrixXd::Identity(2, 2), realisingW(coupled(0.6)), laws::ImpactLawKind::Poisson,
              (VectorXd(2) << 0.7, 0.2).finished(), pc::CertificationDomain::Switched);
  const auto s = sample(p, 5000);
  for (const auto* pair : {&s.worst_S, &s.worst_monotonicity}) {
    // 2 (Lambda1 - Lambda2)^T (bar1 - bar2) = |dgamma+|^2 - |dgamma-|^2 in the G^-1 norm.
    BOOST_TEST(pair->normalised_product == (pair->ratio * pair->ratio - 1.0) / 2.0,
               boost::test_tools::tolerance(1e-9));
  }
  BOOST_TEST(s.max_monotonicity == s.worst_monotonicity.normalised_product,
             boost::test_tools::tolerance(1e-12));
}

BOOST_AUTO_TEST_CASE(reproducible_from_the_seed) {
  const auto p =
      problem(MatrixXd::Identity(2, 2), realisingW(coupled(0.5)), laws::ImpactLawKind::Newton,
              (VectorXd(2) << 0.3, 0.6).finished(), pc::CertificationDomain::Switched);
  const auto a = sample(p, 3000, 42);
  const auto b = sample(p, 3000, 42);
  const auto c = sample(p, 3000, 43);
  BOOST_TEST(a.max_ratio_S == b.max_ratio_S);
  BOOST_TEST(a.worst_S.gamma1_minus == b.worst_S.gamma1_minus);
  BOOST_TEST(a.worst_S.gamma1_minus != c.worst_S.gamma1_minus);
}

// Remark 2: monotone is stronger than dissipative. The generalized Newton law on geometric
// constraints (gamma- <= 0) with normalised coupling 0.8 and eps = (0.9, 0.1) is dissipative,
// T+ <= T- on every sampled impact, yet not monotone: a pair with gamma1-, gamma2- <= 0 has a
// positive eq. 23 product.
BOOST_AUTO_TEST_CASE(dissipative_but_not_monotone) {
  const MatrixXd G = coupled(0.8);
  const VectorXd eps = (VectorXd(2) << 0.9, 0.1).finished();
  const laws::ImpactLaw law{laws::ImpactLawKind::Newton, eps};
  const Eigen::LLT<MatrixXd> llt(G);
  std::mt19937_64 rng(9);
  std::uniform_real_distribution<double> u(-1.0, 0.0);
  double worst_gain = -1.0;
  for (int s = 0; s < 20000; ++s) {
    const VectorXd gm = VectorXd::NullaryExpr(2, [&] { return u(rng); });
    const auto out = laws::applyImpactLaw(law, G, gm, laws::ContactSet::all(2));
    const double Tm = laws::constraintKineticEnergy(llt, gm);
    const double Tp = laws::constraintKineticEnergy(llt, out.gamma_plus);
    worst_gain = std::max(worst_gain, (Tp - Tm) / Tm);
  }
  BOOST_TEST(worst_gain <= 1e-12);  // dissipative
  const auto p = problem(MatrixXd::Identity(2, 2), realisingW(G), laws::ImpactLawKind::Newton, eps,
                         pc::CertificationDomain::Geometric);
  const auto cert = pc::certifyExactly(p);
  BOOST_TEST(!cert.monotone);
  BOOST_REQUIRE(cert.counterexample.has_value());
  const auto& ce = *cert.counterexample;
  BOOST_TEST(ce.gamma1_minus.maxCoeff() <= 0.0);
  BOOST_TEST(ce.gamma2_minus.maxCoeff() <= 0.0);
  BOOST_TEST(ce.product > 0.0);
  // The sampler finds the violation on its own, and the methods agree.
  const auto c = pc::certify(p);
  BOOST_TEST(c.sampled.max_monotonicity > 0.0);
  BOOST_TEST(c.agree);
}

// Equal restitution on random coupled G: every check agrees and the verdict is monotone.
BOOST_AUTO_TEST_CASE(certify_agrees_on_random_equal_restitution) {
  std::mt19937_64 rng(21);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int m = 2; m <= 3; ++m) {
    const MatrixXd A = MatrixXd::NullaryExpr(m + 1, m + 1, [&] { return u(rng); });
    const MatrixXd M = A * A.transpose() + 0.3 * MatrixXd::Identity(m + 1, m + 1);
    const MatrixXd W = MatrixXd::NullaryExpr(m + 1, m, [&] { return u(rng); });
    for (auto kind : kKinds) {
      pc::CertificationOptions o;
      o.sampled.samples = 5000;
      const auto c = pc::certify(
          problem(M, W, kind, VectorXd::Constant(m, 0.6), pc::CertificationDomain::Switched), o);
      BOOST_TEST(c.exact.monotone);
      BOOST_TEST(c.agree);
    }
  }
}

// Sampling is one-sided: with a single pair it usually misses the violation of the coupled
// (0.8, eps = (0.9, 0.1)) law. The exact verdict then still stands, confirmed by its
// counterexample, and the miss is flagged as a warning rather than a disagreement.
BOOST_AUTO_TEST_CASE(a_missed_violation_is_a_warning_not_a_disagreement) {
  const auto p =
      problem(MatrixXd::Identity(2, 2), realisingW(coupled(0.8)), laws::ImpactLawKind::Poisson,
              (VectorXd(2) << 0.9, 0.1).finished(), pc::CertificationDomain::Switched);
  int missed = 0;
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    pc::CertificationOptions o;
    o.sampled.samples = 1;
    o.sampled.seed = seed;
    const auto c = pc::certify(p, o);
    BOOST_TEST(!c.exact.monotone);
    BOOST_TEST(c.agree);
    BOOST_TEST(c.sampling_missed_violation == c.sampled_monotone);
    missed += c.sampling_missed_violation ? 1 : 0;
  }
  BOOST_TEST(missed > 0);
}
