#define BOOST_TEST_MODULE proofs_checks.energy_identity
#include <boost/test/unit_test.hpp>

#include <cmath>

#include "impactkit/proofs_checks/energy_identity.hpp"

using namespace impactkit;

BOOST_AUTO_TEST_CASE(energy_identity_and_dissipativity_hold_for_both_laws) {
  Eigen::Matrix3d G;
  G << 1.0, 0.4, -0.2, 0.4, 0.8, 0.3, -0.2, 0.3, 1.5;
  for (auto kind : {laws::ImpactLawKind::Newton, laws::ImpactLawKind::Poisson}) {
    const laws::ImpactLaw law{kind, Eigen::Vector3d(0.7, 0.7, 0.7)};
    const auto r = proofs_checks::checkEnergyIdentity(G, law, laws::ContactSet{0, 1, 2}, 500, 7);
    BOOST_TEST(r.samples == 500);
    BOOST_TEST(r.max_relative_residual < 1e-12);                // eq. 15 to round-off
    BOOST_TEST(r.max_relative_energy_gain_geometric <= 1e-12);  // Remark 2
  }
}

BOOST_AUTO_TEST_CASE(elastic_single_contact_conserves_energy) {
  // e = 1 on one contact: gamma+ = -gamma-, so T+ = T- exactly for gamma- <= 0 (hand-derived).
  Eigen::Matrix<double, 1, 1> G;
  G << 2.0;
  const laws::ImpactLaw elastic{laws::ImpactLawKind::Newton, Eigen::VectorXd::Constant(1, 1.0)};
  const auto r = proofs_checks::checkEnergyIdentity(G, elastic, laws::ContactSet{0}, 200, 3);
  BOOST_TEST(std::abs(r.max_relative_energy_gain_geometric) < 1e-14);
  BOOST_TEST(r.max_relative_residual < 1e-14);
}
