#define BOOST_TEST_MODULE analysis.lyapunov_spectrum
#include <boost/test/unit_test.hpp>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <functional>
#include <numbers>
#include <unsupported/Eigen/MatrixFunctions>

#include "impactkit/analysis/lyapunov_spectrum.hpp"
#include "impactkit/laws/errors.hpp"

using namespace impactkit;

namespace {

/// The tangent map of a linear flow x' = A x: Phi(t1, t0) = exp(A (t1 - t0)), from Eigen's
/// MatrixFunctions (scaling and squaring), independent of every propagator of the toolkit.
class LinearFlowStepper : public analysis::TangentStepper {
 public:
  explicit LinearFlowStepper(Eigen::MatrixXd A) : A_(std::move(A)) {}
  [[nodiscard]] int dimension() const override { return static_cast<int>(A_.rows()); }
  [[nodiscard]] double time() const override { return t_; }
  analysis::TangentAdvance advance(double t_next, Eigen::MatrixXd& Q) override {
    const Eigen::MatrixXd Phi = (A_ * (t_next - t_)).exp();
    Q = Phi * Q;
    t_ = t_next;
    return {};
  }

 private:
  Eigen::MatrixXd A_;
  double t_ = 0.0;
};

/// The (q, u) generator [[0, I], [-M^-1 K, -M^-1 C]] of M q'' + C q' + K q = 0.
Eigen::MatrixXd mechanicalGenerator(const Eigen::MatrixXd& M, const Eigen::MatrixXd& C,
                                    const Eigen::MatrixXd& K) {
  const Eigen::Index f = M.rows();
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(2 * f, 2 * f);
  A.topRightCorner(f, f).setIdentity();
  const auto llt = M.llt();
  A.bottomLeftCorner(f, f) = -llt.solve(K);
  A.bottomRightCorner(f, f) = -llt.solve(C);
  return A;
}

analysis::LyapunovResult run(const analysis::LyapunovOptions& o, analysis::TangentStepper& s) {
  analysis::LyapunovSpectrum spectrum(o, s.dimension());
  while (spectrum.step(s)) {
  }
  return spectrum.result();
}

// Exponents sorted decreasing and compared against the real parts of A's eigenvalues.
constexpr double kEigenTolerance = 1e-10;  // the claim for a system without contacts

}  // namespace

// Heavy, coupled damping: four real, distinct eigenvalues, a non-normal A. After the transient Q
// spans the Oseledets (here: eigenvector) flags to exp(-gap T_0) ~ 1e-15, each flag is invariant,
// so the summed log R_ii are the real parts exactly (up to round-off).
BOOST_AUTO_TEST_CASE(contact_free_exponents_are_the_real_parts_of_the_eigenvalues) {
  Eigen::MatrixXd M(2, 2), C(2, 2), K(2, 2);
  M << 1.0, 0.0, 0.0, 2.0;
  K << 2.0, -0.5, -0.5, 3.0;
  C << 5.0, -1.0, -1.0, 14.0;
  const Eigen::MatrixXd A = mechanicalGenerator(M, C, K);
  Eigen::EigenSolver<Eigen::MatrixXd> es(A);
  std::vector<double> re;
  for (Eigen::Index i = 0; i < 4; ++i) {
    BOOST_REQUIRE_SMALL(es.eigenvalues()(i).imag(), 1e-12);  // the claim's premise: real
    re.push_back(es.eigenvalues()(i).real());
  }
  std::sort(re.begin(), re.end(), std::greater<>());
  double gap = 1e300;
  for (int i = 0; i + 1 < 4; ++i) gap = std::min(gap, re[i] - re[i + 1]);
  BOOST_REQUIRE_GT(gap, 0.1);
  analysis::LyapunovOptions o;
  o.transient = 35.0 / gap;  // exp(-gap T_0) < 1e-15
  o.t_end = o.transient + 100.0;
  o.renormalise = 0.25;
  LinearFlowStepper s(A);
  const auto r = run(o, s);
  BOOST_REQUIRE_EQUAL(r.exponents.size(), 4);
  for (int i = 0; i < 4; ++i) {
    BOOST_TEST_INFO("exponent " << i << ": " << r.exponents(i) << " vs " << re[i]);
    BOOST_CHECK_SMALL(r.exponents(i) - re[i], kEigenTolerance);
    BOOST_CHECK(!r.killed[i]);
    // Every window sees the same exponent: the uncertainty is round-off.
    BOOST_CHECK_SMALL(r.uncertainty(i), kEigenTolerance);
  }
  BOOST_CHECK_SMALL(r.sum - A.trace(), kEigenTolerance);  // Liouville for the linear flow
  // Kaplan-Yorke of an all-negative spectrum is 0.
  BOOST_CHECK_EQUAL(r.kaplan_yorke, 0.0);
}

// A complex pair -sigma +- i omega_d: the 2-D subspace is invariant and Phi(n T_d) = e^{-sigma n
// T_d} I on it, so over whole damped periods both exponents are -sigma exactly.
BOOST_AUTO_TEST_CASE(contact_free_complex_pair_over_whole_periods) {
  Eigen::MatrixXd M(1, 1), C(1, 1), K(1, 1);
  M << 1.0;
  C << 0.2;
  K << 4.0;
  const Eigen::MatrixXd A = mechanicalGenerator(M, C, K);
  Eigen::EigenSolver<Eigen::MatrixXd> es(A);
  const double sigma = es.eigenvalues()(0).real();
  const double omega_d = std::abs(es.eigenvalues()(0).imag());
  const double Td = 2 * std::numbers::pi / omega_d;
  analysis::LyapunovOptions o;
  o.transient = 0.0;
  o.renormalise = Td / 8;
  o.t_end = 40 * Td;
  o.windows = 10;  // 32 intervals = 4 periods each
  LinearFlowStepper s(A);
  const auto r = run(o, s);
  for (int i = 0; i < 2; ++i) {
    BOOST_TEST_INFO("exponent " << i << ": " << r.exponents(i) << " vs " << sigma);
    BOOST_CHECK_SMALL(r.exponents(i) - sigma, kEigenTolerance);
  }
  // Some exponents only (k = 1): the largest alone.
  o.exponents = 1;
  LinearFlowStepper s1(A);
  const auto r1 = run(o, s1);
  BOOST_REQUIRE_EQUAL(r1.exponents.size(), 1);
  BOOST_CHECK_SMALL(r1.exponents(0) - sigma, kEigenTolerance);
}

// An unstable, expanding linear flow: a positive Kaplan-Yorke dimension against its formula.
BOOST_AUTO_TEST_CASE(kaplan_yorke_dimension_formula) {
  Eigen::VectorXd l(4);
  l << 0.5, 0.1, -0.4, -2.0;  // partial sums 0.5, 0.6, 0.2, -1.8: j = 3
  BOOST_CHECK_CLOSE(analysis::kaplanYorkeDimension(l), 3.0 + 0.2 / 2.0, 1e-12);
  Eigen::VectorXd neg(2);
  neg << -0.1, -1.0;
  BOOST_CHECK_EQUAL(analysis::kaplanYorkeDimension(neg), 0.0);
  Eigen::VectorXd pos(2);
  pos << 0.3, 0.1;
  BOOST_CHECK_EQUAL(analysis::kaplanYorkeDimension(pos), 2.0);
  Eigen::VectorXd inf(3);
  inf << 0.3, -0.1, -std::numeric_limits<double>::infinity();
  BOOST_CHECK_EQUAL(analysis::kaplanYorkeDimension(inf), 2.0);
}

namespace {
/// A linear flow with a "capture" at t_c: Q <- P Q with P the projection killing the last
/// coordinate (a singular saltation matrix), reported as a capture.
class CapturingStepper : public analysis::TangentStepper {
 public:
  CapturingStepper(Eigen::MatrixXd A, double t_c) : A_(std::move(A)), t_c_(t_c) {}
  [[nodiscard]] int dimension() const override { return static_cast<int>(A_.rows()); }
  [[nodiscard]] double time() const override { return t_; }
  analysis::TangentAdvance advance(double t_next, Eigen::MatrixXd& Q) override {
    analysis::TangentAdvance a;
    if (t_ < t_c_ && t_c_ <= t_next) {
      Q = (A_ * (t_c_ - t_)).exp() * Q;
      Eigen::MatrixXd P = Eigen::MatrixXd::Identity(A_.rows(), A_.cols());
      P(A_.rows() - 1, A_.cols() - 1) = 0.0;
      Q = P * Q;
      Q = (A_ * (t_next - t_c_)).exp() * Q;
      a.events = 1;
      a.capture = true;
      a.log_det_saltation = -std::numeric_limits<double>::infinity();
    } else {
      Q = (A_ * (t_next - t_)).exp() * Q;
    }
    t_ = t_next;
    return a;
  }

 private:
  Eigen::MatrixXd A_;
  double t_c_;
  double t_ = 0.0;
};
}  // namespace

// A capture kills one direction: that exponent is -infinity (never NaN), from its window on; the
// others are the remaining eigenvalues' real parts (a diagonal A keeps the invariant flags).
BOOST_AUTO_TEST_CASE(a_capture_gives_minus_infinity_not_nan) {
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(3, 3);
  A.diagonal() << 0.2, -0.3, -1.0;
  analysis::LyapunovOptions o;
  o.transient = 60.0;  // the generic Q_0 aligns with the axes to exp(-0.5 * 60) ~ 1e-13
  o.t_end = 120.0;
  o.renormalise = 0.5;
  CapturingStepper s(A, 97.3);
  const auto r = run(o, s);
  BOOST_CHECK_SMALL(r.exponents(0) - 0.2, 1e-12);
  BOOST_CHECK_SMALL(r.exponents(1) + 0.3, 1e-12);
  BOOST_CHECK(std::isinf(r.exponents(2)) && r.exponents(2) < 0);
  BOOST_CHECK(r.killed[2]);
  BOOST_CHECK_CLOSE(r.killed_at[2], 97.5, 1e-12);  // the end of the interval that held it
  BOOST_CHECK(std::isinf(r.sum) && r.sum < 0);
  BOOST_CHECK_EQUAL(r.captures, 1u);
  // Windows of 6 s from t = 60: the seventh (96..102) and later are -inf, the earlier finite.
  for (int w = 0; w < 10; ++w) {
    BOOST_CHECK(!std::isnan(r.windows(2, w)));
    BOOST_CHECK_EQUAL(std::isinf(r.windows(2, w)), w >= 6);
  }
  BOOST_CHECK_CLOSE(r.kaplan_yorke, 1.0 + 0.2 / 0.3, 1e-9);
}

// A checkpoint taken mid-run and restored into a fresh object continues to the same result bit
// for bit.
BOOST_AUTO_TEST_CASE(state_round_trip_resumes_bit_for_bit) {
  Eigen::MatrixXd A(3, 3);
  A << 0.1, 1.0, 0.0, -1.0, 0.1, 0.5, 0.0, -0.3, -0.8;
  analysis::LyapunovOptions o;
  o.t_end = 30.0;
  o.transient = 3.0;
  o.renormalise = 0.3;
  o.finite_time_intervals = 3;
  LinearFlowStepper s_full(A);
  const auto full = run(o, s_full);
  LinearFlowStepper s(A);
  analysis::LyapunovSpectrum a(o, 3);
  for (int i = 0; i < 47; ++i) a.step(s);
  const std::string text = a.state().dump();
  analysis::LyapunovSpectrum b(o, 3);
  b.restore(nlohmann::json::parse(text));
  while (b.step(s)) {
  }
  const auto r = b.result();
  for (int i = 0; i < 3; ++i) BOOST_CHECK_EQUAL(r.exponents(i), full.exponents(i));
  BOOST_CHECK(r.finite_time == full.finite_time);
  BOOST_CHECK(r.histogram_counts == full.histogram_counts);
  // A state of another dimension is refused.
  analysis::LyapunovSpectrum c(o, 4);
  BOOST_CHECK_THROW(c.restore(nlohmann::json::parse(text)), laws::InputError);
}

BOOST_AUTO_TEST_CASE(bad_options_name_their_field) {
  auto field = [](analysis::LyapunovOptions o, int n) {
    try {
      o.check(n);
    } catch (const laws::InputError& e) {
      return e.field();
    }
    return std::string("(none)");
  };
  analysis::LyapunovOptions o;
  o.t_end = 10.0;
  BOOST_CHECK_EQUAL(field(o, 4), "(none)");
  auto x = o;
  x.exponents = 5;
  BOOST_CHECK_EQUAL(field(x, 4), "lyapunov.exponents");
  x = o;
  x.renormalise = 0;
  BOOST_CHECK_EQUAL(field(x, 4), "lyapunov.renormalise");
  x = o;
  x.transient = 10.0;
  BOOST_CHECK_EQUAL(field(x, 4), "t_end");
  x = o;
  x.transient = -1.0;
  BOOST_CHECK_EQUAL(field(x, 4), "lyapunov.transient");
  x = o;
  x.renormalise = 2.0;  // 5 intervals < 10 windows
  BOOST_CHECK_EQUAL(field(x, 4), "lyapunov.windows");
}
