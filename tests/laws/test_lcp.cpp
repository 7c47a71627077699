/// \file
/// \brief Tests of the exact LCP solvers (lcp.hpp): enumeration against principal pivoting on
/// random SPD problems, a direct check of complementarity and feasibility, closed forms for
/// q >= 0 and diagonal A, degenerate problems, and every error path.
#define BOOST_TEST_MODULE laws.lcp
#include <boost/test/unit_test.hpp>

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

#include "impactkit/laws/lcp.hpp"
#include "matrix_compare.hpp"
#include "random_matrices.hpp"

namespace laws = impactkit::laws;

namespace {

// A = B B^T + shift I (tests/support/random_matrices.hpp): SPD, couplings of both signs.
using impactkit::test::randomSpd;

// Agreement of two exact solvers / of a solution with the LCP conditions, relative to the
// problem scale max(1, |q|_inf, |z|_inf). The random matrices below have condition numbers
// below ~50, so round-off stays many decades under this.
constexpr double kAgreementTolerance = 1e-10;

Eigen::VectorXd randomVector(int m, std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Eigen::VectorXd v(m);
  for (int i = 0; i < m; ++i) v(i) = u(rng);
  return v;
}

double scaleOf(const Eigen::VectorXd& q, const Eigen::VectorXd& z) {
  return std::max({1.0, q.lpNorm<Eigen::Infinity>(), z.lpNorm<Eigen::Infinity>()});
}

// Independent check of 0 <= z ⊥ w = A z + q >= 0, with w recomputed here from A, z, q.
void checkComplementarity(const Eigen::MatrixXd& A, const Eigen::VectorXd& q,
                          const laws::LcpSolution& s) {
  const Eigen::VectorXd w = A * s.z + q;
  const double tol = kAgreementTolerance * scaleOf(q, s.z);
  BOOST_TEST(s.z.minCoeff() >= -tol);
  BOOST_TEST(w.minCoeff() >= -tol);
  BOOST_TEST(std::abs(s.z.dot(w)) <= tol * scaleOf(q, s.z));
  BOOST_TEST((s.w - w).lpNorm<Eigen::Infinity>() <= tol);
}

laws::LcpOptions withMethod(laws::LcpMethod method) {
  laws::LcpOptions o;
  o.method = method;
  return o;
}

}  // namespace

BOOST_AUTO_TEST_CASE(enumeration_agrees_with_pivoting_on_random_spd_up_to_m10) {
  std::mt19937 rng(20261213);
  const auto enumeration = withMethod(laws::LcpMethod::Enumeration);
  const auto pivoting = withMethod(laws::LcpMethod::PrincipalPivoting);
  int cases = 0;
  for (int m = 1; m <= 10; ++m) {  // the cross-check range, beyond kMaxEnumerationSize
    for (int trial = 0; trial < 400; ++trial) {
      const Eigen::MatrixXd A = randomSpd(m, rng);
      const Eigen::VectorXd q = randomVector(m, rng);
      const laws::LcpSolution e = laws::solveLcp(A, q, enumeration);
      const laws::LcpSolution p = laws::solveLcp(A, q, pivoting);
      BOOST_TEST((e.method == laws::LcpMethod::Enumeration));
      BOOST_TEST((p.method == laws::LcpMethod::PrincipalPivoting));
      BOOST_TEST((e.z - p.z).lpNorm<Eigen::Infinity>() <= kAgreementTolerance * scaleOf(q, e.z),
                 "m = " << m << " trial " << trial);
      checkComplementarity(A, q, e);
      ++cases;
    }
  }
  BOOST_TEST(cases == 4000);
}

BOOST_AUTO_TEST_CASE(pivoting_satisfies_complementarity_for_m12_to_20) {
  std::mt19937 rng(7);
  for (int m = 12; m <= 20; ++m) {
    for (int trial = 0; trial < 50; ++trial) {
      const Eigen::MatrixXd A = randomSpd(m, rng);
      const Eigen::VectorXd q = randomVector(m, rng);
      const laws::LcpSolution s = laws::solveLcp(A, q);  // Automatic -> pivoting above 4
      BOOST_TEST((s.method == laws::LcpMethod::PrincipalPivoting));
      checkComplementarity(A, q, s);
      BOOST_TEST(s.residual <= laws::LcpOptions{}.residual_tolerance);
    }
  }
}

BOOST_AUTO_TEST_CASE(automatic_uses_enumeration_up_to_the_documented_size) {
  std::mt19937 rng(3);
  for (int m : {1, laws::kMaxEnumerationSize}) {
    const auto s = laws::solveLcp(randomSpd(m, rng), randomVector(m, rng));
    BOOST_TEST((s.method == laws::LcpMethod::Enumeration));
  }
  const int m = laws::kMaxEnumerationSize + 1;
  const auto s = laws::solveLcp(randomSpd(m, rng), randomVector(m, rng));
  BOOST_TEST((s.method == laws::LcpMethod::PrincipalPivoting));
}

BOOST_AUTO_TEST_CASE(nonnegative_q_gives_zero_z) {
  // q >= 0: z = 0, w = q solves the LCP, and it is the only solution (A is a P-matrix).
  std::mt19937 rng(11);
  for (auto method : {laws::LcpMethod::Enumeration, laws::LcpMethod::PrincipalPivoting}) {
    for (int m = 1; m <= 8; ++m) {
      const Eigen::MatrixXd A = randomSpd(m, rng);
      const Eigen::VectorXd q = randomVector(m, rng).cwiseAbs();
      const auto s = laws::solveLcp(A, q, withMethod(method));
      BOOST_TEST(s.z.lpNorm<Eigen::Infinity>() == 0.0);
      BOOST_TEST(s.w.isApprox(q, 1e-15));
      BOOST_TEST(s.candidates == 1);  // the sign-pattern guess (empty set) is right at once
    }
  }
}

BOOST_AUTO_TEST_CASE(diagonal_matrix_decouples) {
  // A = diag(a): the LCP splits into m scalar ones, z_i = max(0, -q_i) / a_ii.
  std::mt19937 rng(13);
  std::uniform_real_distribution<double> pos(0.1, 10.0);
  for (auto method : {laws::LcpMethod::Enumeration, laws::LcpMethod::PrincipalPivoting}) {
    for (int m = 1; m <= 12; ++m) {
      Eigen::VectorXd a(m);
      for (int i = 0; i < m; ++i) a(i) = pos(rng);
      const Eigen::MatrixXd A = a.asDiagonal();
      const Eigen::VectorXd q = randomVector(m, rng);
      if (method == laws::LcpMethod::Enumeration && m > laws::kMaxEnumerationSize) continue;
      const auto s = laws::solveLcp(A, q, withMethod(method));
      for (int i = 0; i < m; ++i) {
        const double expected = std::max(0.0, -q(i)) / a(i);
        BOOST_TEST(s.z(i) == expected, boost::test_tools::tolerance(1e-14));
      }
    }
  }
}

BOOST_AUTO_TEST_CASE(two_by_two_hand_case) {
  // A = [[2, 1], [1, 2]], q = (-3, 1). Guess {0}: z_0 = 3/2, w_1 = 1 + 3/2 > 0: feasible.
  Eigen::Matrix2d A;
  A << 2, 1, 1, 2;
  const Eigen::Vector2d q(-3, 1);
  for (auto method : {laws::LcpMethod::Enumeration, laws::LcpMethod::PrincipalPivoting}) {
    const auto s = laws::solveLcp(A, q, withMethod(method));
    BOOST_TEST(s.z(0) == 1.5, boost::test_tools::tolerance(1e-15));
    BOOST_TEST(s.z(1) == 0.0);
    BOOST_TEST(s.w(0) == 0.0, boost::test_tools::tolerance(1e-15));
    BOOST_TEST(s.w(1) == 2.5, boost::test_tools::tolerance(1e-15));
  }
  // A = [[1, -0.9], [-0.9, 1]], q = (-1, 0.5): guess {0} gives w_1 = 0.5 - 0.9 < 0, so both are
  // active: z = A^-1 (1, -0.5) = (1 - 0.45, 0.9 - 0.5) / 0.19 = (0.55, 0.4) / 0.19.
  Eigen::Matrix2d B;
  B << 1, -0.9, -0.9, 1;
  const Eigen::Vector2d r(-1, 0.5);
  for (auto method : {laws::LcpMethod::Enumeration, laws::LcpMethod::PrincipalPivoting}) {
    const auto s = laws::solveLcp(B, r, withMethod(method));
    IMPACTKIT_EXPECT_APPROX(s.z, Eigen::Vector2d(0.55 / 0.19, 0.4 / 0.19), 1e-13);
    BOOST_TEST(s.w.lpNorm<Eigen::Infinity>() <= 1e-14);
    BOOST_TEST(s.candidates >= 2);  // the sign-pattern guess was wrong
  }
}

BOOST_AUTO_TEST_CASE(degenerate_problems) {
  for (auto method : {laws::LcpMethod::Enumeration, laws::LcpMethod::PrincipalPivoting}) {
    const auto opt = withMethod(method);
    // q = 0: z = w = 0.
    const auto s0 = laws::solveLcp(Eigen::Matrix3d::Identity() * 2.0, Eigen::Vector3d::Zero(), opt);
    BOOST_TEST(s0.z.lpNorm<Eigen::Infinity>() == 0.0);
    BOOST_TEST(s0.w.lpNorm<Eigen::Infinity>() == 0.0);
    // A = I, q = (0, -1, 0): z = (0, 1, 0), w = 0.
    const auto s1 = laws::solveLcp(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0, -1, 0), opt);
    IMPACTKIT_EXPECT_APPROX(s1.z, Eigen::Vector3d(0, 1, 0), 1e-15);
    BOOST_TEST(s1.w.lpNorm<Eigen::Infinity>() == 0.0);
    // A = [[2, 1], [1, 2]], q = (-2, -1): z = (1, 0) with w_1 = -1 + 1 = 0 = z_1, a degenerate
    // component (both zero) that round-off must not upset.
    Eigen::Matrix2d A;
    A << 2, 1, 1, 2;
    const auto s2 = laws::solveLcp(A, Eigen::Vector2d(-2, -1), opt);
    IMPACTKIT_EXPECT_APPROX(s2.z, Eigen::Vector2d(1, 0), 1e-14);
    BOOST_TEST(std::abs(s2.w(1)) <= 1e-15);
    // The same at a scale where the degenerate value is computed with round-off: 0.1 * 3 != 0.3.
    const auto s3 = laws::solveLcp(A * 0.1, Eigen::Vector2d(-0.2, -0.1) * 3.0, opt);
    IMPACTKIT_EXPECT_APPROX(s3.z, Eigen::Vector2d(3, 0), 1e-13);
    BOOST_TEST(s3.residual <= 1e-14);
  }
}

BOOST_AUTO_TEST_CASE(empty_problem) {
  const auto s = laws::solveLcp(Eigen::MatrixXd(0, 0), Eigen::VectorXd(0));
  BOOST_TEST(s.z.size() == 0);
  BOOST_TEST(s.w.size() == 0);
  BOOST_TEST(s.residual == 0.0);
}

BOOST_AUTO_TEST_CASE(reused_solution_storage_gives_the_same_answers) {
  // solveLcp(A, q, out) reuses `out`; stale contents from a previous (larger) call must not leak.
  std::mt19937 rng(17);
  laws::LcpSolution reused;
  for (int trial = 0; trial < 200; ++trial) {
    const int m = 1 + trial % 6;
    const Eigen::MatrixXd A = randomSpd(m, rng);
    const Eigen::VectorXd q = randomVector(m, rng);
    laws::solveLcp(A, q, reused);
    const laws::LcpSolution fresh = laws::solveLcp(A, q);
    BOOST_TEST(reused.z.size() == m);
    BOOST_TEST((reused.z - fresh.z).lpNorm<Eigen::Infinity>() == 0.0);
  }
}

namespace {
// Runs f, which must throw LcpError whose message contains `fragment`.
template <class F>
void expectLcpError(F&& f, const std::string& fragment) {
  bool thrown = false;
  try {
    f();
  } catch (const laws::LcpError& e) {
    thrown = true;
    BOOST_TEST(std::string(e.what()).find(fragment) != std::string::npos,
               "message '" << e.what() << "' should contain '" << fragment << "'");
  }
  BOOST_TEST(thrown, "expected LcpError containing '" << fragment << "'");
}
}  // namespace

BOOST_AUTO_TEST_CASE(errors_are_reported) {
  for (auto method : {laws::LcpMethod::Enumeration, laws::LcpMethod::PrincipalPivoting}) {
    const auto opt = withMethod(method);
    // Indefinite (eigenvalues 3, -1): the sign-pattern guess {0, 1} needs its 2x2 block.
    Eigen::Matrix2d indefinite;
    indefinite << 1, 2, 2, 1;
    expectLcpError([&] { (void)laws::solveLcp(indefinite, Eigen::Vector2d(-1, -1), opt); },
                   "not positive definite");
    // Negative definite 1x1.
    expectLcpError(
        [&] {
          (void)laws::solveLcp(-Eigen::Matrix<double, 1, 1>::Identity(),
                               Eigen::Matrix<double, 1, 1>(-1.0), opt);
        },
        "not positive definite");
    // Size mismatches.
    expectLcpError(
        [&] { (void)laws::solveLcp(Eigen::Matrix2d::Identity(), Eigen::Vector3d(-1, 0, 1), opt); },
        "size mismatch");
    expectLcpError(
        [&] { (void)laws::solveLcp(Eigen::MatrixXd::Identity(2, 3), Eigen::Vector2d(-1, 0), opt); },
        "size mismatch");
    // Non-finite data.
    const double nan = std::numeric_limits<double>::quiet_NaN();
    const double inf = std::numeric_limits<double>::infinity();
    expectLcpError(
        [&] { (void)laws::solveLcp(Eigen::Matrix2d::Identity(), Eigen::Vector2d(nan, 0), opt); },
        "NaN");
    Eigen::Matrix2d bad = Eigen::Matrix2d::Identity();
    bad(0, 1) = nan;
    expectLcpError([&] { (void)laws::solveLcp(bad, Eigen::Vector2d(-1, -1), opt); }, "NaN");
    expectLcpError(
        [&] { (void)laws::solveLcp(Eigen::Matrix2d::Identity(), Eigen::Vector2d(inf, 0), opt); },
        "Inf");
  }
  // Enumeration refused above its hard cap even when asked for.
  const int m = 25;
  expectLcpError(
      [&] {
        (void)laws::solveLcp(Eigen::MatrixXd::Identity(m, m), Eigen::VectorXd::Constant(m, -1.0),
                             withMethod(laws::LcpMethod::Enumeration));
      },
      "too large for enumeration");
}

BOOST_AUTO_TEST_CASE(pivot_cap_is_reported) {
  // A coupled problem whose sign-pattern guess is wrong needs at least one pivot; a cap of 0
  // pivots must be reported, not silently return the infeasible guess.
  Eigen::Matrix2d B;
  B << 1, -0.9, -0.9, 1;
  laws::LcpOptions opt = withMethod(laws::LcpMethod::PrincipalPivoting);
  opt.max_pivots = 0;
  expectLcpError([&] { (void)laws::solveLcp(B, Eigen::Vector2d(-1, 0.5), opt); },
                 "did not terminate");
}

BOOST_AUTO_TEST_CASE(method_names) {
  BOOST_TEST(laws::toString(laws::LcpMethod::Automatic) == "automatic");
  BOOST_TEST(laws::toString(laws::LcpMethod::Enumeration) == "enumeration");
  BOOST_TEST(laws::toString(laws::LcpMethod::PrincipalPivoting) == "principal-pivoting");
}

BOOST_AUTO_TEST_CASE(residual_failure_prints_the_tolerance_as_given) {
  // A random SPD problem solves to a round-off residual > 0 (checked first); a residual
  // tolerance below it must fail, and the message must print the tolerance as it was set
  // (std::to_string printed 1e-20 as "0.000000").
  std::mt19937 rng(11);
  const int m = 6;
  const Eigen::MatrixXd A = randomSpd(m, rng);
  const Eigen::VectorXd q = randomVector(m, rng);
  const auto solved = laws::solveLcp(A, q, withMethod(laws::LcpMethod::PrincipalPivoting));
  BOOST_TEST_REQUIRE(solved.residual > 1e-20, "residual " << solved.residual);
  for (const auto& [tolerance, text] :
       {std::pair{1e-20, "1e-20"}, std::pair{2.5e-21, "2.5e-21"}, std::pair{0.0, "0 "}}) {
    if (!(solved.residual > tolerance)) continue;
    laws::LcpOptions opt = withMethod(laws::LcpMethod::PrincipalPivoting);
    opt.residual_tolerance = tolerance;
    expectLcpError([&] { (void)laws::solveLcp(A, q, opt); },
                   std::string("exceeds tolerance ") + text);
  }
  laws::LcpOptions opt = withMethod(laws::LcpMethod::Enumeration);
  opt.residual_tolerance = 1e-20;
  try {
    (void)laws::solveLcp(A, q, opt);
    BOOST_ERROR("expected LcpError for a residual tolerance of 1e-20");
  } catch (const laws::LcpError& e) {
    const std::string what = e.what();
    BOOST_TEST(what.find("0.000000") == std::string::npos, what);
    BOOST_TEST(what.find("tolerance 1e-20 (size 6, method enumeration)") != std::string::npos,
               what);
  }
}
