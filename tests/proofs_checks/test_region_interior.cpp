/// \file
/// \brief Tests of the inscribed-ball LP of region_interior.hpp against cones solved by hand (a
/// half-line, a quadrant, a wedge with t* = sqrt(2) - 1, a line, a cone with a zero row) and
/// against a second algorithm: a brute-force grid search of max_x min(min_i a_i^T x / |a_i|, 1)
/// over the box [-1, 1]^2 for random planar cones.
#define BOOST_TEST_MODULE proofs_checks.region_interior
#include <boost/test/unit_test.hpp>

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <random>

#include "impactkit/proofs_checks/region_interior.hpp"
#include "matrix_compare.hpp"

namespace pc = impactkit::proofs_checks;
using Eigen::MatrixXd;
using Eigen::VectorXd;

namespace {

constexpr double kLpTolerance = 1e-9;

// min_i a_i^T x / |a_i| over the nonzero rows, capped at 1 (the LP's objective at x).
double depthAt(const MatrixXd& rows, const VectorXd& x) {
  double t = 1.0;
  for (Eigen::Index r = 0; r < rows.rows(); ++r) {
    const double n = rows.row(r).norm();
    if (n > 0.0) t = std::min(t, rows.row(r).dot(x) / n);
  }
  return t;
}

}  // namespace

// {x >= 0} in R^1: the ball of radius 1 around x* = 1 (the box caps it).
BOOST_AUTO_TEST_CASE(half_line) {
  pc::RegionInteriorSolver solver;
  const auto r = solver.solve(MatrixXd::Constant(1, 1, 3.0));
  BOOST_TEST(r.full_dimensional);
  BOOST_TEST(r.depth == 1.0, boost::test_tools::tolerance(kLpTolerance));
  IMPACTKIT_EXPECT_APPROX(r.point, VectorXd::Constant(1, 1.0), kLpTolerance);
  BOOST_TEST(r.rows_used == 1);
}

// The positive quadrant: x* = (1, 1), t* = 1.
BOOST_AUTO_TEST_CASE(quadrant) {
  pc::RegionInteriorSolver solver;
  const auto r = solver.solve(MatrixXd::Identity(2, 2) * 0.5);
  BOOST_TEST(r.full_dimensional);
  BOOST_TEST(r.depth == 1.0, boost::test_tools::tolerance(kLpTolerance));
  IMPACTKIT_EXPECT_APPROX(r.point, VectorXd::Constant(2, 1.0), kLpTolerance);
}

// The wedge x1 >= 0, x2 - x1 >= 0 in the unit box: at the optimum x2 = 1, x1 = t and
// (1 - t) / sqrt(2) = t, so t* = 1 / (1 + sqrt(2)) = sqrt(2) - 1 at x* = (t*, 1).
BOOST_AUTO_TEST_CASE(wedge_by_hand) {
  MatrixXd rows(2, 2);
  rows << 1.0, 0.0, -1.0, 1.0;
  pc::RegionInteriorSolver solver;
  const auto r = solver.solve(rows);
  const double t = std::sqrt(2.0) - 1.0;
  BOOST_TEST(r.full_dimensional);
  BOOST_TEST(r.depth == t, boost::test_tools::tolerance(kLpTolerance));
  IMPACTKIT_EXPECT_APPROX(r.point, (VectorXd(2) << t, 1.0).finished(), 1e-8);
  BOOST_TEST(depthAt(rows, r.point) >= r.depth - kLpTolerance);
}

// {x >= 0, -x >= 0}: a point, not full-dimensional; a zero row is dropped, not counted.
BOOST_AUTO_TEST_CASE(lower_dimensional_and_zero_rows) {
  pc::RegionInteriorSolver solver;
  MatrixXd line(2, 1);
  line << 1.0, -1.0;
  const auto r = solver.solve(line);
  BOOST_TEST(!r.full_dimensional);
  BOOST_TEST(r.depth <= kLpTolerance);
  MatrixXd with_zero(3, 2);
  with_zero << 1.0, 0.0, 1e-14, -1e-14, 0.0, 1.0;
  const auto z = solver.solve(with_zero);
  BOOST_TEST(z.rows_used == 2);
  BOOST_TEST(z.full_dimensional);
  BOOST_TEST(z.depth == 1.0, boost::test_tools::tolerance(kLpTolerance));
}

// Second algorithm: grid search over the box. The objective is 1-Lipschitz in x (unit rows), so
// the grid optimum is within h / sqrt(2) * sqrt(2) = h of t* (h: the grid step) and never above it.
BOOST_AUTO_TEST_CASE(random_planar_cones_match_grid_search) {
  std::mt19937 rng(99);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  pc::RegionInteriorSolver solver;  // reused between calls
  constexpr int kGrid = 200;
  const double h = 2.0 / kGrid;
  int full = 0;
  for (int trial = 0; trial < 40; ++trial) {
    const int r = 1 + trial % 4;
    MatrixXd rows(r, 2);
    for (int i = 0; i < r; ++i) rows.row(i) << u(rng), u(rng);
    double best = -std::numeric_limits<double>::infinity();
    for (int a = 0; a <= kGrid; ++a) {
      for (int b = 0; b <= kGrid; ++b) {
        const VectorXd x = (VectorXd(2) << -1.0 + a * h, -1.0 + b * h).finished();
        best = std::max(best, depthAt(rows, x));
      }
    }
    const auto lp = solver.solve(rows);
    if (best > h) {
      BOOST_TEST(lp.full_dimensional, "trial " << trial);
      BOOST_TEST(lp.depth >= best - 1e-9, "trial " << trial);
      BOOST_TEST(lp.depth <= best + h, "trial " << trial);
      BOOST_TEST(depthAt(rows, lp.point) >= lp.depth - kLpTolerance);
      BOOST_TEST(lp.point.cwiseAbs().maxCoeff() <= 1.0 + kLpTolerance);
      ++full;
    } else if (best < -h) {
      BOOST_TEST(!lp.full_dimensional, "trial " << trial);
    }
  }
  BOOST_TEST(full >= 10);
}
