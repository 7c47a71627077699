#include "impactkit/core/examples/cantilever_modes.hpp"

#include <boost/math/tools/roots.hpp>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

namespace impactkit::core {
namespace {

// Bracketing root solve to full double precision; throws if the bracket holds no sign change.
template <class F>
double solveBracketed(F f, double lo, double hi, const char* what) {
  if (f(lo) * f(hi) > 0.0)
    throw std::runtime_error(std::string(what) + ": no sign change in bracket");
  std::uintmax_t max_iter = 200;
  const auto tol = boost::math::tools::eps_tolerance<double>(52);
  const auto [a, b] = boost::math::tools::toms748_solve(f, lo, hi, tol, max_iter);
  if (max_iter >= 200)
    throw std::runtime_error(std::string(what) + ": root solve did not converge");
  return 0.5 * (a + b);
}

}  // namespace

double cantileverEigenvalue(int i) {
  if (i < 1) throw std::invalid_argument("cantilever mode index must be >= 1");
  // cos b cosh b + 1 changes sign on [(i - 1/2) pi, (i + 1/2) pi] exactly once, near (i - 1/2) pi.
  // Divide by cosh b to keep the function O(1): cos b + 1 / cosh b.
  const auto f = [](double b) { return std::cos(b) + 1.0 / std::cosh(b); };
  const double pi = std::numbers::pi;
  return solveBracketed(f, (static_cast<double>(i) - 0.5) * pi - 0.5 * pi + 1e-9,
                        (static_cast<double>(i) - 0.5) * pi + 0.5 * pi - 1e-9,
                        "cantilever eigenvalue");
}

CantileverMode::CantileverMode(int i) : b(cantileverEigenvalue(i)) {
  if (i <= kPrintedFormModes) {
    sigma = (std::cos(b) + std::cosh(b)) / (std::sin(b) + std::sinh(b));
    return;
  }
  // sigma and (sigma - 1) e^b / 2 with numerator and denominator scaled by 2 e^-b: no cosh
  // overflow (b > 710 from mode 227 on) and no cancellation in
  // sigma - 1 = (cos b - sin b + e^-b) / (sin b + sinh b).
  stable_ = true;
  const double e = std::exp(-b);
  const double denominator = 1.0 - e * e + 2.0 * std::sin(b) * e;  // 2 (sin b + sinh b) e^-b
  sigma = (1.0 + e * e + 2.0 * std::cos(b) * e) / denominator;
  growth_ = (std::cos(b) - std::sin(b) + e) / denominator;
}

double CantileverMode::hyperbolic(double x) const {
  // -cosh x + sigma sinh x = (sigma - 1) e^x / 2 - (sigma + 1) e^-x / 2, both terms O(1) on
  // 0 <= x <= b (the printed form subtracts two terms of size e^x).
  return growth_ * std::exp(x - b) - 0.5 * (sigma + 1.0) * std::exp(-x);
}

double CantileverMode::value(double xi) const {
  const double x = b * xi;
  if (stable_) return std::cos(x) - sigma * std::sin(x) + hyperbolic(x);
  return std::cos(x) - std::cosh(x) + sigma * (-std::sin(x) + std::sinh(x));
}

double CantileverMode::secondDerivative(double xi) const {
  const double x = b * xi;
  if (stable_) return b * b * (-std::cos(x) + sigma * std::sin(x) + hyperbolic(x));
  return b * b * (-std::cos(x) - std::cosh(x) + sigma * (std::sin(x) + std::sinh(x)));
}

double CantileverMode::integral() const {
  return -2.0 * sigma / b;
}

std::vector<double> cantileverNodes(int i) {
  const CantileverMode mode(i);
  std::vector<double> nodes;
  // Sample finely (a mode i has i - 1 interior zeros, spaced about pi / b apart), then polish.
  const int samples = 200 * i;
  const auto f = [&](double xi) { return mode.value(xi); };
  double prev_x = 1e-6;
  double prev_f = f(prev_x);
  for (int s = 1; s <= samples; ++s) {
    const double x = static_cast<double>(s) / samples;
    const double fx = f(x);
    if (prev_f * fx < 0.0) nodes.push_back(solveBracketed(f, prev_x, x, "cantilever node"));
    prev_x = x;
    prev_f = fx;
  }
  return nodes;
}

}  // namespace impactkit::core
