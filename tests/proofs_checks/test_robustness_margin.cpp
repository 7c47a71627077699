// The Ipopt robustness margin against a bisection with the exact certificate along the same
// direction (an independent method), and its verification.
#define BOOST_TEST_MODULE proofs_checks.robustness_margin
#include <boost/test/unit_test.hpp>

#include <Eigen/Cholesky>

#include "impactkit/proofs_checks/exact_certificate.hpp"
#include "impactkit/proofs_checks/robustness_margin.hpp"

namespace pc = impactkit::proofs_checks;
namespace laws = impactkit::laws;
using Eigen::MatrixXd;
using Eigen::VectorXd;

namespace {

pc::CertificationProblem coupledProblem(double c, laws::ImpactLawKind kind, const VectorXd& eps) {
  const MatrixXd G = (MatrixXd(2, 2) << 1.0, c, c, 1.0).finished();
  return pc::CertificationProblem(
      MatrixXd::Identity(2, 2), MatrixXd(Eigen::LLT<MatrixXd>(G).matrixU()),
      laws::ImpactLaw{kind, eps}, pc::CertificationDomain::Switched, {laws::ContactSet::all(2)});
}

bool monotoneAt(const pc::CertificationProblem& p, const VectorXd& eps) {
  return pc::certifyExactly(p.withRestitution(eps)).monotone;
}

// The first t in [0, 1.5] at which the verdict differs from the one at t = 0, by bisection.
double bisect(const pc::CertificationProblem& p, const VectorXd& eps, const VectorXd& d) {
  const bool start = monotoneAt(p, eps);
  double lo = 0.0, hi = 1.5;
  BOOST_REQUIRE(monotoneAt(p, (eps + hi * d).cwiseMax(0.0).cwiseMin(1.0)) != start);
  for (int k = 0; k < 50; ++k) {
    const double mid = 0.5 * (lo + hi);
    if (monotoneAt(p, eps + mid * d) == start) {
      lo = mid;
    } else {
      hi = mid;
    }
  }
  return hi;
}

}  // namespace

BOOST_AUTO_TEST_CASE(margin_to_non_monotone_agrees_with_bisection) {
  for (auto kind : {laws::ImpactLawKind::Newton, laws::ImpactLawKind::Poisson}) {
    const VectorXd eps = (VectorXd(2) << 0.5, 0.5).finished();
    const auto p = coupledProblem(0.8, kind, eps);
    const auto margin = pc::robustnessMargin(p);
    BOOST_TEST(margin.direction == "to_non_monotone");
    BOOST_REQUIRE(margin.found);
    BOOST_TEST(!monotoneAt(p, margin.restitution));  // verified independently
    const VectorXd d = margin.restitution - eps;
    BOOST_TEST(margin.distance == d.norm(), boost::test_tools::tolerance(1e-12));
    // Along the same direction the verdict flips at (nearly) the reported point.
    BOOST_TEST(bisect(p, eps, d) == 1.0, boost::test_tools::tolerance(1e-3));
  }
}

BOOST_AUTO_TEST_CASE(margin_to_monotone_agrees_with_bisection) {
  for (auto kind : {laws::ImpactLawKind::Newton, laws::ImpactLawKind::Poisson}) {
    const VectorXd eps = (VectorXd(2) << 0.9, 0.1).finished();
    const auto p = coupledProblem(0.8, kind, eps);
    const auto margin = pc::robustnessMargin(p);
    BOOST_TEST(margin.direction == "to_monotone");
    BOOST_REQUIRE(margin.found);
    BOOST_TEST(monotoneAt(p, margin.restitution));
    BOOST_TEST(margin.L_S_at_restitution <= 1.0 + 1e-9);
    const VectorXd d = margin.restitution - eps;
    BOOST_TEST(bisect(p, eps, d) == 1.0, boost::test_tools::tolerance(1e-3));
  }
}

// One contact: every law is monotone for every eps in [0, 1] (closed form), so no verified
// non-monotone restitution can exist.
BOOST_AUTO_TEST_CASE(one_contact_cannot_be_broken) {
  const pc::CertificationProblem p(
      MatrixXd::Identity(1, 1), MatrixXd::Identity(1, 1),
      laws::ImpactLaw{laws::ImpactLawKind::Poisson, VectorXd::Constant(1, 0.4)},
      pc::CertificationDomain::Switched, {laws::ContactSet::all(1)});
  BOOST_TEST(!pc::robustnessMargin(p).found);
}
