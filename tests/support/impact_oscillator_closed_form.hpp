#pragma once
/// \file
/// \brief The impact oscillator's period-1 orbit in closed form (a copy of the derivation in
/// tests/analysis/test_periodic_orbit.cpp, shared by the tests of the impact map, the
/// bifurcation diagram and the basins): the independent reference those tests compare with.

#include <Eigen/Dense>
#include <cmath>
#include <numbers>

#include "impactkit/core/examples/examples.hpp"

namespace impactkit::test {

// The impact oscillator's period-1 orbit by hand (the derivation of
// tests/core/test_tangent_oscillator.cpp): m q'' + c q' + k q = F cos(omega t), stop at q = g_r,
// Newton restitution e. Free flight x = x_p + H(s) x_h (x_p the T-periodic particular
// solution, H the damped oscillator's transition); after the impact at phase tau with velocity
// v the state is (g_r, -e v), one period later (g_r, v): two equations in (tau, v). Monodromy
// from just after the impact: S H(T), S = [-e 0; (a+ + e a-)/v -e].
struct ClosedFormOscillator {
  core::ImpactOscillatorParameters p;
  double T = 0.0, A = 0.0, B = 0.0, alpha = 0.0, wd = 0.0, wn2 = 0.0;

  explicit ClosedFormOscillator(const core::ImpactOscillatorParameters& par) : p(par) {
    T = 2.0 * std::numbers::pi / p.omega;
    const double a = p.k - p.m * p.omega * p.omega, b = p.c * p.omega;
    A = p.F * a / (a * a + b * b);
    B = p.F * b / (a * a + b * b);
    alpha = p.c / (2.0 * p.m);
    wn2 = p.k / p.m;
    wd = std::sqrt(wn2 - alpha * alpha);
  }
  [[nodiscard]] Eigen::Vector2d particular(double t) const {
    const double w = p.omega;
    return {A * std::cos(w * t) + B * std::sin(w * t),
            w * (B * std::cos(w * t) - A * std::sin(w * t))};
  }
  [[nodiscard]] Eigen::Matrix2d H(double s) const {
    const double ex = std::exp(-alpha * s), cs = std::cos(wd * s), sn = std::sin(wd * s);
    Eigen::Matrix2d h;
    h << cs + alpha / wd * sn, sn / wd,  //
        -wn2 / wd * sn, cs - alpha / wd * sn;
    return ex * h;
  }
  [[nodiscard]] Eigen::Vector2d residual(double tau, double v) const {
    const Eigen::Vector2d xp = particular(tau);
    return H(T) * (Eigen::Vector2d(p.g_r, -p.restitution * v) - xp) -
           (Eigen::Vector2d(p.g_r, v) - xp);
  }
  [[nodiscard]] Eigen::Matrix2d saltation(double tau, double v) const {
    const double e = p.restitution;
    const double base = p.F * std::cos(p.omega * tau) - p.k * p.g_r;
    const double a_minus = (base - p.c * v) / p.m;
    const double a_plus = (base + p.c * e * v) / p.m;
    Eigen::Matrix2d S;
    S << -e, 0.0, (a_plus + e * a_minus) / v, -e;
    return S;
  }
  // Newton on the two conditions (central-difference Jacobian of the closed form).
  [[nodiscard]] Eigen::Vector2d solve(Eigen::Vector2d x) const {
    for (int it = 0; it < 60; ++it) {
      const Eigen::Vector2d r = residual(x(0), x(1));
      if (r.norm() < 1e-15) break;
      Eigen::Matrix2d J;
      for (int j = 0; j < 2; ++j) {
        Eigen::Vector2d xp = x, xm = x;
        xp(j) += 1e-7;
        xm(j) -= 1e-7;
        J.col(j) = (residual(xp(0), xp(1)) - residual(xm(0), xm(1))) / 2e-7;
      }
      x -= J.partialPivLu().solve(r);
    }
    return x;
  }
  // The orbit's state at t = 0 mod T with the impact phase tau in (0, T).
  [[nodiscard]] Eigen::Vector2d stateAtZero(double tau, double v) const {
    tau = tau - T * std::floor(tau / T);
    const Eigen::Vector2d xh = Eigen::Vector2d(p.g_r, -p.restitution * v) - particular(tau);
    return particular(0.0) + H(T - tau) * xh;
  }
  [[nodiscard]] Eigen::Vector2cd multipliers(double tau, double v) const {
    return Eigen::EigenSolver<Eigen::Matrix2d>(saltation(tau, v) * H(T)).eigenvalues();
  }
};

}  // namespace impactkit::test
