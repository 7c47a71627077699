#define BOOST_TEST_MODULE core.examples
#include <boost/math/quadrature/gauss.hpp>
#include <boost/math/quadrature/gauss_kronrod.hpp>
#include <boost/test/unit_test.hpp>

#include <cmath>
#include <functional>
#include <limits>
#include <numbers>
#include <vector>

#include "impactkit/core/engine/slave_simulation.hpp"
#include "impactkit/core/examples/cantilever_modes.hpp"
#include "impactkit/core/examples/examples.hpp"
#include "impactkit/core/model/linear_lagrangian_system.hpp"

using namespace impactkit::core;

namespace {
constexpr double kEpsilon = std::numeric_limits<double>::epsilon();
double integrate(const std::function<double(double)>& f) {
  return boost::math::quadrature::gauss_kronrod<double, 61>::integrate(f, 0.0, 1.0, 15, 1e-14);
}
/// Composite 20-point Gauss-Legendre on 256 panels: about one period of the fastest integrand
/// below (modes 300 x 300: cos(2 b x), b = 941) per panel, where the rule is exact to round-off.
double integrateOscillatory(const std::function<double(double)>& f) {
  constexpr int kPanels = 256;
  double sum = 0.0;
  for (int k = 0; k < kPanels; ++k) {
    sum += boost::math::quadrature::gauss<double, 20>::integrate(
        f, static_cast<double>(k) / kPanels, static_cast<double>(k + 1) / kPanels);
  }
  return sum;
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
  BOOST_TEST(exampleNames().size() == 3u);
  BOOST_CHECK_THROW((void)exampleByName("triple-mass"), std::invalid_argument);
}

BOOST_AUTO_TEST_CASE(impact_oscillator_is_the_documented_system) {
  // m q'' + c q' + k q = F cos(omega t), g = g_r - q >= 0, Newton with restitution e.
  const ImpactOscillatorParameters p;
  const auto d = exampleByName("impact-oscillator");
  BOOST_TEST(d.name == "impact-oscillator");
  BOOST_TEST(d.M(0, 0) == p.m);
  BOOST_TEST(d.C(0, 0) == p.c);
  BOOST_TEST(d.K(0, 0) == p.k);
  BOOST_TEST(d.W(0, 0) == -1.0);
  BOOST_TEST(d.g_r(0) == p.g_r);
  BOOST_TEST(d.forcing.value(0.0)(0) == p.F);
  BOOST_TEST((d.impact_law.kind == impactkit::laws::ImpactLawKind::Newton));
  BOOST_TEST(d.impact_law.restitution(0) == p.restitution);
  const LinearLagrangianSystem sys(d);  // validates, the initial states admissible
  BOOST_TEST(sys.gap(d.master->q0, 0.0)(0) > 0.0);
}

// ---------------------------------------------------------------------------------------------
// The beam with N modes and m supports (issue 16, --modes / --contacts)

BOOST_AUTO_TEST_CASE(cantilever_eigenvalues_follow_the_asymptotic_formula) {
  // cos b = -1 / cosh b ~ -2 e^-b near b0 = (k - 1/2) pi: b_k = b0 + (-1)^(k+1) 2 e^-b0 + ...
  // (relative second-order term below 1 % from k = 3 on), and b_k = b0 to round-off for large k.
  const double pi = std::numbers::pi;
  for (int k = 3; k <= kMaxBeamModes; ++k) {
    const double b0 = (k - 0.5) * pi;
    const double delta = (k % 2 == 1 ? 2.0 : -2.0) * std::exp(-b0);
    const double b = cantileverEigenvalue(k);
    BOOST_TEST(std::abs(b - b0 - delta) <= 0.01 * std::abs(delta) + 4.0 * kEpsilon * b0,
               "k = " << k << ": b = " << b);
  }
  // Increasing, one per interval.
  for (int k = 1; k < 40; ++k) BOOST_TEST(cantileverEigenvalue(k + 1) > cantileverEigenvalue(k));
}

BOOST_AUTO_TEST_CASE(high_modes_are_orthonormal_and_finite) {
  // int_0^1 v_i v_j = delta_ij and int v_i'' v_j'' = b_i^4 delta_ij (an identity of the modes of
  // a self-adjoint problem), on modes whose printed form loses digits (7: 9 digits) or overflows
  // (300: cosh b = inf); |v_i(1)| = 2 at the free end for every mode of this normalisation.
  const int modes[] = {2, 4, 7, 12, 41, 300};
  for (int i : modes) {
    const CantileverMode vi(i);
    BOOST_TEST(std::isfinite(vi.sigma));
    BOOST_TEST(std::abs(std::abs(vi.value(1.0)) - 2.0) < 1e-12, "mode " << i);
    for (int j : modes) {
      if (j < i) continue;
      const CantileverMode vj(j);
      const double mass = integrateOscillatory([&](double x) { return vi.value(x) * vj.value(x); });
      BOOST_TEST(std::abs(mass - (i == j ? 1.0 : 0.0)) < 1e-10, "modes " << i << ", " << j);
      const double stiff = integrateOscillatory(
          [&](double x) { return vi.secondDerivative(x) * vj.secondDerivative(x); });
      const double scale = std::pow(vi.b, 2) * std::pow(vj.b, 2);
      BOOST_TEST(std::abs(stiff - (i == j ? scale : 0.0)) < 1e-9 * scale,
                 "modes " << i << ", " << j);
    }
    BOOST_TEST(std::abs(vi.integral() -
                        integrateOscillatory([&](double x) { return vi.value(x); })) < 1e-11);
  }
}

BOOST_AUTO_TEST_CASE(beam_with_n_modes_and_m_supports) {
  BeamParameters p;
  p.modes = 12;
  p.contacts = 3;
  const LinearLagrangianSystem beam(beamExample(p));
  BOOST_TEST(beam.dofs() == 12);
  BOOST_TEST(beam.contacts() == 3);
  for (int i = 0; i < 12; ++i)
    BOOST_TEST(beam.K()(i, i) == std::pow(cantileverEigenvalue(i + 1), 4));
  // Supports at x/l = 0.5, 0.725, 0.95: W = -v(x_c).
  const double xs[] = {0.5, 0.725, 0.95};
  for (int j = 0; j < 3; ++j) {
    BOOST_TEST(beam.W()(7, j) == -CantileverMode(8).value(xs[j]));
    BOOST_TEST(beam.gap(beam.description().master->q0, 0.0)(j) > 0.0);
  }
  // The first three modes and the paper's initial states are the 3-mode model's.
  const LinearLagrangianSystem paper(beamExample());
  BOOST_TEST(beam.description().master->q0.head(3) == paper.description().master->q0);
  BOOST_TEST(beam.description().slave->q0.head(3) == paper.description().slave->q0);
  BOOST_TEST(beam.description().slave->q0.tail(9).isZero(0.0));
  p.modes = 1;
  BOOST_TEST(beamExample(p).slave->q0(0) == -0.14);
  for (int bad : {0, kMaxBeamModes + 1}) {
    p.modes = bad;
    BOOST_CHECK_THROW((void)beamExample(p), std::invalid_argument);
  }
  p.modes = 3;
  p.contacts = 0;
  BOOST_CHECK_THROW((void)beamExample(p), std::invalid_argument);
}

BOOST_AUTO_TEST_CASE(observer_on_a_larger_beam_has_v_non_increasing) {
  // Theorem 1 on the 12-mode beam with 3 supports (the exact flow takes its sparse products
  // here: z has 4 * 12 + 5 = 53 entries): V(t) = 1/2 v^T M v + 1/2 e^T K e is non-increasing
  // at every output instant, to round-off.
  BeamParameters p;
  p.modes = 12;
  p.contacts = 3;
  const LinearLagrangianSystem sys(beamExample(p));
  const auto& d = sys.description();
  SimulationOptions opt;
  opt.integrator.kind = IntegratorKind::Exact;
  opt.dt_output = 0.01;
  std::vector<double> V;
  RunHooks hooks;
  hooks.on_sample = [&](const Sample& s) { V.push_back(sys.incrementalEnergy(s.e, s.v)); };
  const auto r = simulateObserver(sys, *d.master, *d.slave, 4.0, opt, {}, hooks);
  BOOST_TEST_REQUIRE(V.size() > 300u);
  BOOST_TEST(r.log.size() > 3u);
  for (std::size_t k = 1; k < V.size(); ++k)
    BOOST_TEST(V[k] <= V[k - 1] + 1e-12 * V.front(), "sample " << k);
  BOOST_TEST(V.back() < V.front());
}
