#pragma once
/// \file
/// \brief Matrix comparison with a stated tolerance for Boost.Test (in the spirit of Drake's
/// CompareMatrices and Pinocchio's isApprox): on failure the message prints both matrices, the
/// largest entrywise difference and the bound it exceeded.
///
///     BOOST_TEST(impactkit::test::approx(actual, expected, 1e-12));
///     IMPACTKIT_EXPECT_APPROX(actual, expected, 1e-12);   // the same, shorter
///
/// The tolerance is relative to the expected matrix's scale and absolute below 1:
///     max_ij |actual_ij - expected_ij| <= tol * max(1, max_ij |expected_ij|).
/// Sizes must match; a NaN (or opposite infinities) anywhere fails.

#include <boost/test/unit_test.hpp>

#include <Eigen/Core>
#include <algorithm>
#include <cmath>

namespace impactkit::test {

template <class A, class B>
boost::test_tools::predicate_result approx(const Eigen::MatrixBase<A>& actual,
                                           const Eigen::MatrixBase<B>& expected, double tol) {
  boost::test_tools::predicate_result result(true);
  if (actual.rows() != expected.rows() || actual.cols() != expected.cols()) {
    result = false;
    result.message() << "sizes differ: actual " << actual.rows() << "x" << actual.cols()
                     << ", expected " << expected.rows() << "x" << expected.cols();
    return result;
  }
  double diff = 0.0;
  double scale = 1.0;
  bool finite = true;
  for (Eigen::Index j = 0; j < actual.cols(); ++j) {
    for (Eigen::Index i = 0; i < actual.rows(); ++i) {
      const double a = actual(i, j);
      const double e = expected(i, j);
      const double d = std::abs(a - e);
      finite = finite && !std::isnan(d);  // NaN in either, or inf - inf
      diff = std::max(diff, d);
      scale = std::max(scale, std::abs(e));
    }
  }
  const double bound = tol * scale;
  if (!finite || !(diff <= bound)) {
    const Eigen::IOFormat fmt(Eigen::FullPrecision, 0, ", ", "\n", "  [", "]");
    result = false;
    result.message() << "matrices differ\nactual:\n"
                     << actual.format(fmt) << "\nexpected:\n"
                     << expected.format(fmt) << "\nmax |actual - expected| = " << diff
                     << (finite ? " > " : " (NaN present), bound ") << bound << " = tol " << tol
                     << " x max(1, max |expected|)";
  }
  return result;
}

}  // namespace impactkit::test

/// BOOST_TEST of impactkit::test::approx at the caller's line.
#define IMPACTKIT_EXPECT_APPROX(actual, expected, tol) \
  BOOST_TEST(::impactkit::test::approx((actual), (expected), (tol)))
