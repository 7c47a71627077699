#define BOOST_TEST_MODULE core.harmonic_signal
#include <boost/test/unit_test.hpp>

#include <cmath>
#include <numbers>

#include "impactkit/core/model/harmonic_signal.hpp"

using impactkit::core::Harmonic;
using impactkit::core::HarmonicSignal;

BOOST_AUTO_TEST_CASE(empty_signal_is_zero) {
  const HarmonicSignal s(3);
  BOOST_TEST(s.isZero());
  BOOST_TEST(s.value(1.7).isZero(0.0));
  BOOST_TEST(s.derivative(1.7).isZero(0.0));
  BOOST_TEST(s.bound() == 0.0);
}

BOOST_AUTO_TEST_CASE(sum_of_harmonics_against_closed_form) {
  const HarmonicSignal s(2, {Harmonic{Eigen::Vector2d(1.0, -2.0), 3.0, 0.25},
                             Harmonic{Eigen::Vector2d(0.5, 0.0), 7.0, -1.0}});
  const double t = 0.8;
  const Eigen::Vector2d expected = std::cos(3.0 * t + 0.25) * Eigen::Vector2d(1.0, -2.0) +
                                   std::cos(7.0 * t - 1.0) * Eigen::Vector2d(0.5, 0.0);
  BOOST_TEST(s.value(t).isApprox(expected, 1e-15));
  // Derivatives against central differences (an independent route), step h = 1e-5: error O(h^2).
  const double h = 1e-5;
  const Eigen::VectorXd fd = (s.value(t + h) - s.value(t - h)) / (2 * h);
  BOOST_TEST((s.derivative(t) - fd).norm() < 1e-8);
  Eigen::VectorXd d2;
  s.secondDerivative(t, d2);
  const Eigen::VectorXd fd2 = (s.derivative(t + h) - s.derivative(t - h)) / (2 * h);
  BOOST_TEST((d2 - fd2).norm() < 1e-7);
  BOOST_TEST(s.maxFrequency() == 7.0);
}

BOOST_AUTO_TEST_CASE(bound_dominates_samples) {
  const HarmonicSignal s(2, {Harmonic{Eigen::Vector2d(1.0, -2.0), 3.0, 0.25},
                             Harmonic{Eigen::Vector2d(0.5, 0.5), std::numbers::sqrt2, 0.0}});
  double sup = 0.0;
  for (int k = 0; k < 20000; ++k) sup = std::max(sup, s.value(0.01 * k).norm());
  BOOST_TEST(sup <= s.bound());
  // One harmonic: the bound is attained.
  const HarmonicSignal one(2, {Harmonic{Eigen::Vector2d(3.0, 4.0), 2.0, 0.0}});
  BOOST_TEST(one.bound() == 5.0);
  BOOST_TEST(one.value(0.0).norm() == 5.0);
}

BOOST_AUTO_TEST_CASE(rejects_wrong_dimension_and_nan) {
  BOOST_CHECK_THROW(HarmonicSignal(2, {Harmonic{Eigen::Vector3d(1, 2, 3), 1.0, 0.0}}),
                    std::invalid_argument);
  BOOST_CHECK_THROW(HarmonicSignal(1, {Harmonic{Eigen::VectorXd::Constant(1, NAN), 1.0, 0.0}}),
                    std::invalid_argument);
}
