/// \file
/// \brief Tests of CertificationProblem against closed forms: the Delassus matrix of a two-mass
/// system (G = W^T M^-1 W by hand), the norms |x|_{G^-1} and |v|_M, the normalised coupling, the
/// subsets of --all-subsets in mask order, withRestitution, the domain names, and every
/// validation error.
#define BOOST_TEST_MODULE proofs_checks.certification_problem
#include <boost/test/unit_test.hpp>

#include <Eigen/Core>
#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include "impactkit/proofs_checks/certification_problem.hpp"
#include "matrix_compare.hpp"

namespace pc = impactkit::proofs_checks;
namespace laws = impactkit::laws;
using Eigen::MatrixXd;
using Eigen::VectorXd;

namespace {

constexpr double kRoundOff = 1e-13;

// M = diag(2, 3); contact 0 is the gap q0 - q1, contact 1 the gap q1: W = [[1, 0], [-1, 1]].
// G = W^T M^-1 W = [[1/2 + 1/3, -1/3], [-1/3, 1/3]] = [[5/6, -1/3], [-1/3, 1/3]].
MatrixXd twoMassM() {
  return (MatrixXd(2, 2) << 2.0, 0.0, 0.0, 3.0).finished();
}
MatrixXd twoMassW() {
  return (MatrixXd(2, 2) << 1.0, 0.0, -1.0, 1.0).finished();
}

pc::CertificationProblem twoMass(std::vector<laws::ContactSet> closed = {
                                     laws::ContactSet::all(2)}) {
  return {twoMassM(), twoMassW(),
          laws::ImpactLaw{laws::ImpactLawKind::Poisson, VectorXd::Constant(2, 0.5)},
          pc::CertificationDomain::Geometric, std::move(closed)};
}

}  // namespace

BOOST_AUTO_TEST_CASE(delassus_and_norms_by_hand) {
  const auto p = twoMass();
  const MatrixXd G = (MatrixXd(2, 2) << 5.0 / 6, -1.0 / 3, -1.0 / 3, 1.0 / 3).finished();
  IMPACTKIT_EXPECT_APPROX(p.G(), G, kRoundOff);
  IMPACTKIT_EXPECT_APPROX(p.massInverseW(),
                          (MatrixXd(2, 2) << 0.5, 0.0, -1.0 / 3, 1.0 / 3).finished(), kRoundOff);
  BOOST_TEST(p.contacts() == 2);
  BOOST_TEST(p.dofs() == 2);
  // G^-1 = 1 / det [[1/3, 1/3], [1/3, 5/6]], det = 5/18 - 1/9 = 1/6: G^-1 = [[2, 2], [2, 5]].
  const VectorXd x = (VectorXd(2) << 1.0, -2.0).finished();
  const double xGx = 2 * 1 + 2 * 2 * (1 * -2.0) + 5 * 4;  // x^T G^-1 x = 14
  BOOST_TEST(p.normGInverse(x) == std::sqrt(xGx), boost::test_tools::tolerance(kRoundOff));
  const VectorXd v = (VectorXd(2) << 3.0, 1.0).finished();
  BOOST_TEST(p.normM(v) == std::sqrt(2.0 * 9 + 3.0 * 1), boost::test_tools::tolerance(kRoundOff));
  // |G_01| / sqrt(G_00 G_11) = (1/3) / sqrt(5/18).
  BOOST_TEST(p.normalisedCoupling() == (1.0 / 3) / std::sqrt(5.0 / 18),
             boost::test_tools::tolerance(kRoundOff));
  BOOST_TEST((p.domain() == pc::CertificationDomain::Geometric));
  BOOST_TEST(p.closedSets().size() == 1U);
}

BOOST_AUTO_TEST_CASE(one_contact_has_no_coupling) {
  const pc::CertificationProblem p(
      MatrixXd::Identity(2, 2) * 4.0, (MatrixXd(2, 1) << 1.0, 1.0).finished(),
      laws::ImpactLaw{laws::ImpactLawKind::Newton, VectorXd::Constant(1, 1.0)},
      pc::CertificationDomain::Switched, {laws::ContactSet{0}});
  IMPACTKIT_EXPECT_APPROX(p.G(), MatrixXd::Constant(1, 1, 0.5), kRoundOff);
  BOOST_TEST(p.normalisedCoupling() == 0.0);
  BOOST_TEST(p.normGInverse(VectorXd::Constant(1, 3.0)) == 3.0 / std::sqrt(0.5),
             boost::test_tools::tolerance(kRoundOff));
}

BOOST_AUTO_TEST_CASE(with_restitution_keeps_the_system) {
  const auto p = twoMass();
  const auto q = p.withRestitution((VectorXd(2) << 0.0, 1.0).finished());
  IMPACTKIT_EXPECT_APPROX(q.G(), p.G(), 0.0);
  IMPACTKIT_EXPECT_APPROX(q.law().restitution, (VectorXd(2) << 0.0, 1.0).finished(), 0.0);
  BOOST_TEST((q.law().kind == p.law().kind));
  BOOST_TEST((q.closedSets() == p.closedSets()));
  BOOST_CHECK_THROW((void)p.withRestitution(VectorXd::Constant(2, 1.5)), std::invalid_argument);
}

BOOST_AUTO_TEST_CASE(all_nonempty_subsets_in_mask_order) {
  const auto s = pc::CertificationProblem::allNonemptySubsets(3);
  const std::vector<laws::ContactSet> expected = {{0}, {1}, {0, 1}, {2}, {0, 2}, {1, 2}, {0, 1, 2}};
  BOOST_TEST_REQUIRE(s.size() == expected.size());
  for (std::size_t i = 0; i < s.size(); ++i) BOOST_TEST((s[i] == expected[i]), "subset " << i);
  BOOST_CHECK_THROW((void)pc::CertificationProblem::allNonemptySubsets(0), std::invalid_argument);
  BOOST_CHECK_THROW((void)pc::CertificationProblem::allNonemptySubsets(21), std::invalid_argument);
}

BOOST_AUTO_TEST_CASE(domain_names) {
  for (auto d : {pc::CertificationDomain::Switched, pc::CertificationDomain::Geometric}) {
    BOOST_TEST((pc::certificationDomainFromString(pc::toString(d)) == d));
  }
  BOOST_TEST(pc::toString(pc::CertificationDomain::Switched) == "switched");
  try {
    (void)pc::certificationDomainFromString("sliding");
    BOOST_FAIL("no exception");
  } catch (const std::invalid_argument& e) {
    BOOST_TEST(std::string(e.what()).find("sliding") != std::string::npos);
  }
}

BOOST_AUTO_TEST_CASE(invalid_problems_are_refused) {
  const laws::ImpactLaw law{laws::ImpactLawKind::Newton, VectorXd::Constant(2, 0.5)};
  const auto all = std::vector<laws::ContactSet>{laws::ContactSet::all(2)};
  const auto sw = pc::CertificationDomain::Switched;
  auto make = [&](MatrixXd M, MatrixXd W, laws::ImpactLaw l, std::vector<laws::ContactSet> J) {
    return pc::CertificationProblem(std::move(M), std::move(W), std::move(l), sw, std::move(J));
  };
  // M not square, not SPD; W with the wrong row count, rank deficient (G singular).
  BOOST_CHECK_THROW(make(MatrixXd::Identity(2, 3), twoMassW(), law, all), std::invalid_argument);
  BOOST_CHECK_THROW(make(-twoMassM(), twoMassW(), law, all), std::invalid_argument);
  BOOST_CHECK_THROW(make(MatrixXd::Identity(3, 3), twoMassW(), law, all), std::invalid_argument);
  BOOST_CHECK_THROW(make(twoMassM(), (MatrixXd(2, 2) << 1, 1, 1, 1).finished(), law, all),
                    std::invalid_argument);
  // Restitution outside [0, 1] or of the wrong size.
  BOOST_CHECK_THROW(
      make(twoMassM(), twoMassW(),
           laws::ImpactLaw{laws::ImpactLawKind::Newton, VectorXd::Constant(2, -0.1)}, all),
      std::invalid_argument);
  BOOST_CHECK_THROW(
      make(twoMassM(), twoMassW(),
           laws::ImpactLaw{laws::ImpactLawKind::Newton, VectorXd::Constant(3, 0.5)}, all),
      std::invalid_argument);
  // No closed set, an empty one, one naming a missing contact.
  BOOST_CHECK_THROW(make(twoMassM(), twoMassW(), law, {}), std::invalid_argument);
  BOOST_CHECK_THROW(make(twoMassM(), twoMassW(), law, {laws::ContactSet{}}), std::invalid_argument);
  BOOST_CHECK_THROW(make(twoMassM(), twoMassW(), law, {laws::ContactSet{0, 2}}),
                    std::invalid_argument);
}
