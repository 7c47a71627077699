#define BOOST_TEST_MODULE core.examples
#include <boost/math/quadrature/gauss_kronrod.hpp>
#include <boost/test/unit_test.hpp>

#include <cmath>
#include <functional>

#include "impactkit/core/examples/cantilever_modes.hpp"
#include "impactkit/core/examples/examples.hpp"
#include "impactkit/core/model/linear_lagrangian_system.hpp"

using namespace impactkit::core;

namespace {
double integrate(const std::function<double(double)>& f) {
  return boost::math::quadrature::gauss_kronrod<double, 61>::integrate(f, 0.0, 1.0, 15, 1e-14);
}
}  // namespace

BOOST_AUTO_TEST_CASE(cantilever_eigenvalues) {
  // Tabulated roots of cos(b) cosh(b) + 1 = 0 (e.g. Blevins, Formulas for Natural Frequency).
  const double expected[] = {1.8751040687119611, 4.6940911329741745, 7.8547574382376126};
  for (int i = 1; i <= 3; ++i) {
    const double b = cantileverEigenvalue(i);
    BOOST_TEST(b == expected[i - 1], boost::test_tools::tolerance(1e-13));
    BOOST_TEST(std::abs(std::cos(b) * std::cosh(b) + 1.0) < 1e-12 * std::cosh(b));
  }
  BOOST_CHECK_THROW((void)cantileverEigenvalue(0), std::invalid_argument);
}

BOOST_AUTO_TEST_CASE(mode_three_nodes) {
  const auto nodes = cantileverNodes(3);
  BOOST_REQUIRE(nodes.size() == 2u);
  const CantileverMode v3(3);
  for (double x : nodes) BOOST_TEST(std::abs(v3.value(x)) < 1e-12);
  // Tabulated node positions of the third cantilever mode: x/l = 0.504, 0.868.
  BOOST_TEST(std::abs(nodes[0] - 0.5036) < 1e-4);
  BOOST_TEST(std::abs(nodes[1] - 0.8677) < 1e-4);
  BOOST_TEST(cantileverNodes(1).empty());
  BOOST_TEST(cantileverNodes(2).size() == 1u);
}

BOOST_AUTO_TEST_CASE(orthonormality_stiffness_and_forcing_by_quadrature) {
  for (int i = 1; i <= 3; ++i) {
    const CantileverMode vi(i);
    for (int j = 1; j <= 3; ++j) {
      const CantileverMode vj(j);
      const double mass = integrate([&](double x) { return vi.value(x) * vj.value(x); });
      BOOST_TEST(mass == (i == j ? 1.0 : 0.0), boost::test_tools::tolerance(1e-10));
      const double stiff =
          integrate([&](double x) { return vi.secondDerivative(x) * vj.secondDerivative(x); });
      const double expected = i == j ? std::pow(vi.b, 4) : 0.0;
      BOOST_TEST(std::abs(stiff - expected) < 1e-8 * std::pow(vi.b, 4));
    }
    // eq. 52 uses int_0^1 v_i dxi = -2 sigma_i / b_i.
    BOOST_TEST(vi.integral() == integrate([&](double x) { return vi.value(x); }),
               boost::test_tools::tolerance(1e-11));
    // v'' against a central difference.
    const double h = 1e-4, x = 0.37;
    const double fd = (vi.value(x + h) - 2 * vi.value(x) + vi.value(x - h)) / (h * h);
    BOOST_TEST(std::abs(fd - vi.secondDerivative(x)) < 1e-5 * std::pow(vi.b, 2));
  }
}

BOOST_AUTO_TEST_CASE(beam_example_assembly) {
  const BeamParameters p;
  const LinearLagrangianSystem beam(beamExample(p));
  BOOST_TEST(beam.dofs() == 3);
  BOOST_TEST(beam.contacts() == 1);
  BOOST_TEST(beam.M().isApprox(Eigen::Matrix3d::Identity()));
  BOOST_TEST(beam.C().isApprox(0.085 * Eigen::Matrix3d::Identity()));
  for (int i = 0; i < 3; ++i)
    BOOST_TEST(beam.K()(i, i) == std::pow(cantileverEigenvalue(i + 1), 4));
  // The support sits on a node of mode 3: W_3 = 0 (mode 3 is decoupled from the impact).
  BOOST_TEST(std::abs(beam.W()(2, 0)) < 1e-12);
  // With eq. 49 as printed v_1(x_c) < 0, so W = -v(x_c) has W_1 > 0.
  const CantileverMode v1(1);
  BOOST_TEST(v1.value(cantileverNodes(3)[1]) < 0.0);
  BOOST_TEST(beam.W()(0, 0) > 0.0);
  // Forcing amplitude of eq. 52: f_i = -2 rho A l sigma_i / (beta_i l) e0 omega^2.
  for (int i = 0; i < 3; ++i) {
    const CantileverMode v(i + 1);
    const double expected = -2.0 * p.rhoAl * v.sigma / v.b * p.e0 * p.omega * p.omega;
    BOOST_TEST(beam.forcing().value(0.0)(i) == expected, boost::test_tools::tolerance(1e-14));
  }
  // The master's initial state is admissible with the rheonomic offset r(0) = -e0.
  BOOST_TEST(beam.gap(beam.description().master->q0, 0.0)(0) > 0.0);
  BOOST_TEST(beam.gapOffset().value(0.0)(0) == -p.e0);
  // A stop moving with the frame has no offset.
  BeamParameters moving = p;
  moving.frame_in_gap = false;
  BOOST_TEST(beamExample(moving).gap_offset.isZero());
  BeamParameters first_node = p;
  first_node.node = 1;
  const auto b1 = beamExample(first_node);
  BOOST_TEST(std::abs(b1.W(2, 0)) < 1e-12);
  BOOST_TEST(std::abs(b1.W(0, 0) - beam.W()(0, 0)) > 0.1);
  first_node.node = 3;
  BOOST_CHECK_THROW((void)beamExample(first_node), std::invalid_argument);
}

BOOST_AUTO_TEST_CASE(double_mass_example_parameters) {
  const auto d = doubleMassExample();
  // eq. 46 with the paper's values.
  BOOST_TEST(d.M.isApprox(2.0 * Eigen::Matrix2d::Identity()));
  Eigen::Matrix2d K;
  K << 2, -1, -1, 1;
  BOOST_TEST(d.K.isApprox(K));
  BOOST_TEST(d.forcing.value(0.0).isApprox(Eigen::Vector2d(0, 5)));
  BOOST_TEST((d.impact_law.kind == impactkit::laws::ImpactLawKind::Poisson));
  BOOST_TEST(exampleNames().size() == 2u);
  BOOST_CHECK_THROW((void)exampleByName("triple-mass"), std::invalid_argument);
}
