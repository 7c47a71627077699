#define BOOST_TEST_MODULE analysis.observer_result
#include <boost/test/unit_test.hpp>

#include <cmath>
#include <sstream>

#include "impactkit/analysis/figure.hpp"
#include "impactkit/analysis/observer_result.hpp"
#include "impactkit/core/examples/cantilever_modes.hpp"
#include "impactkit/core/examples/examples.hpp"

using namespace impactkit;

namespace {
core::Sample sample(double t, core::SampleKind kind, const Eigen::VectorXd& e,
                    const Eigen::VectorXd& v) {
  core::Sample s;
  s.t = t;
  s.kind = kind;
  s.q_m = Eigen::VectorXd::Zero(e.size());
  s.u_m = Eigen::VectorXd::Zero(e.size());
  s.q_s = -e;
  s.u_s = -v;
  s.e = e;
  s.v = v;
  return s;
}
}  // namespace

BOOST_AUTO_TEST_CASE(modal_energies_sum_to_V_and_are_eq_53_for_the_beam) {
  const core::LinearLagrangianSystem beam(core::beamExample());
  const auto basis = analysis::modalBasis(beam);
  const Eigen::Vector3d e(0.19, 0.023, 0.0081), v(0.3, -0.1, 0.05);
  Eigen::VectorXd Vi;
  analysis::modalEnergies(basis, e, v, Vi);
  BOOST_TEST(Vi.sum() == analysis::observerEnergy(beam, e, v), boost::test_tools::tolerance(1e-14));
  for (int i = 0; i < 3; ++i) {  // eq. 53 with rho A l = 1, EI / l^3 = 1
    const double b = core::CantileverMode(i + 1).b;
    const double expected = 0.5 * v(i) * v(i) + 0.5 * std::pow(b, 4) * e(i) * e(i);
    BOOST_TEST(Vi(i) == expected, boost::test_tools::tolerance(1e-12));
  }
  // Double mass: M, K not both diagonal; the sum still is V.
  const core::LinearLagrangianSystem dm(core::doubleMassExample());
  analysis::modalEnergies(analysis::modalBasis(dm), Eigen::Vector2d(0.3, -0.7),
                          Eigen::Vector2d(1.0, 0.2), Vi);
  BOOST_TEST(
      Vi.sum() == dm.incrementalEnergy(Eigen::Vector2d(0.3, -0.7), Eigen::Vector2d(1.0, 0.2)),
      boost::test_tools::tolerance(1e-14));
}

BOOST_AUTO_TEST_CASE(recorder_finds_increases_report_times_and_the_sync_time) {
  const core::LinearLagrangianSystem dm(core::doubleMassExample());
  std::stringstream csv;
  analysis::ObserverRecorder rec(dm, true, true, &csv);
  // V = v^2 (M = 2 I, K-part zero with e = 0): 1, then 0.25 at t = 1, up to 0.36 just after an
  // "event" at t = 1.5 (an increase of 0.11), then 1e-8 from t = 3 on.
  const Eigen::Vector2d zero(0, 0);
  auto V = [&](double value) { return Eigen::Vector2d(std::sqrt(value), 0.0); };
  rec(sample(0.0, core::SampleKind::Grid, zero, V(1.0)));
  rec(sample(1.0, core::SampleKind::Grid, zero, V(0.25)));
  rec(sample(1.5, core::SampleKind::BeforeEvent, zero, V(0.25)));
  rec(sample(1.5, core::SampleKind::AfterEvent, zero, V(0.36)));
  rec(sample(2.0, core::SampleKind::Grid, zero, V(0.2)));
  rec(sample(3.0, core::SampleKind::Grid, zero, V(1e-8)));
  rec(sample(5.0, core::SampleKind::Grid, zero, V(1e-9)));
  const auto sum = rec.finish();
  BOOST_TEST(sum.V0 == 1.0, boost::test_tools::tolerance(1e-15));
  BOOST_TEST(sum.max_V_increase == 0.11, boost::test_tools::tolerance(1e-12));
  BOOST_TEST(sum.max_V_increase_t == 1.5);
  BOOST_TEST(sum.V_at.at(1.0) == 0.25, boost::test_tools::tolerance(1e-15));
  BOOST_TEST(sum.V_at.at(2.0) == 0.2, boost::test_tools::tolerance(1e-15));
  BOOST_TEST(sum.V_at.at(5.0) == 1e-9, boost::test_tools::tolerance(1e-12));
  BOOST_TEST(sum.V_at.count(10.0) == 0u);
  BOOST_REQUIRE(sum.sync_time.has_value());
  BOOST_TEST(*sum.sync_time == 3.0);
  // One header line plus one line per sample, each with every column.
  std::string line;
  int lines = 0;
  while (std::getline(csv, line)) {
    ++lines;
    BOOST_TEST(std::count(line.begin(), line.end(), ',') + 1 ==
               static_cast<long>(rec.columns().size()));
  }
  BOOST_TEST(lines == 8);
  // The figure script names the V column of this file.
  const auto script = analysis::figureScript(dm, rec, analysis::FigureLayout::DoubleMass, "t");
  BOOST_TEST(script.find("using 1:" + std::to_string(rec.column("V"))) != std::string::npos);
  BOOST_TEST(script.find("set logscale y") != std::string::npos);
}
