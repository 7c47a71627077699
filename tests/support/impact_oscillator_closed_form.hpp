#pragma once
/// \file
/// \brief The period-1 orbit of the single-DOF impact oscillator by hand, the independent
/// reference of the tangent (tests/core/test_tangent_oscillator.cpp) and of the periodic-orbit
/// tools (tests/analysis/test_periodic_orbit.cpp).
///
/// m q'' + c q' + k q = F cos(omega t) with the stop at q = g_r (g = g_r - q) and Newton
/// restitution e:
///  - free flight: x = x_p + x_h with the T-periodic particular solution
///    x_p = (A cos wt + B sin wt, w (B cos wt - A sin wt)), (k - m w^2) A + c w B = F,
///    (k - m w^2) B - c w A = 0, and the homogeneous part x_h(s) = H(s) x_h(0) with the damped
///    oscillator's closed-form transition H (alpha = c / 2m, w_d = sqrt(k/m - alpha^2));
///  - periodicity: after the impact at phase tau with velocity v > 0 the state is (g_r, -e v),
///    one period T later it is (g_r, v) again: H(T) [(g_r, -e v) - x_p(tau)] = (g_r, v) - x_p(tau),
///    two scalar equations in (tau, v), solved by Newton (solve);
///  - monodromy from just after an impact: S H(T), with the saltation matrix of (T1),
///    h = g_r - q, hdot = -v, R_x = diag(1, -e), a-+ = (F cos w tau - c u-+ - k g_r) / m:
///    S = [-e 0; (a+ + e a-) / v  -e].

#include <Eigen/Dense>
#include <cmath>
#include <numbers>

#include "impactkit/core/examples/examples.hpp"

namespace impactkit::test {

struct ImpactOscillatorClosedForm {
  core::ImpactOscillatorParameters p;
  double T = 0.0, A = 0.0, B = 0.0, alpha = 0.0, wd = 0.0, wn2 = 0.0;

  explicit ImpactOscillatorClosedForm(const core::ImpactOscillatorParameters& par) : p(par) {
    T = 2.0 * std::numbers::pi / p.omega;
    const double a = p.k - p.m * p.omega * p.omega, b = p.c * p.omega;
    A = p.F * a / (a * a + b * b);
    B = p.F * b / (a * a + b * b);
    alpha = p.c / (2.0 * p.m);
    wn2 = p.k / p.m;
    wd = std::sqrt(wn2 - alpha * alpha);
  }
  /// x_p(t) = (q, q').
  [[nodiscard]] Eigen::Vector2d particular(double t) const {
    const double w = p.omega;
    return {A * std::cos(w * t) + B * std::sin(w * t),
            w * (B * std::cos(w * t) - A * std::sin(w * t))};
  }
  /// The damped oscillator's transition over s.
  [[nodiscard]] Eigen::Matrix2d H(double s) const {
    const double ex = std::exp(-alpha * s), cs = std::cos(wd * s), sn = std::sin(wd * s);
    Eigen::Matrix2d h;
    h << cs + alpha / wd * sn, sn / wd,  //
        -wn2 / wd * sn, cs - alpha / wd * sn;
    return ex * h;
  }
  /// The two periodicity conditions at (tau, v).
  [[nodiscard]] Eigen::Vector2d residual(double tau, double v) const {
    const Eigen::Vector2d xp = particular(tau);
    return H(T) * (Eigen::Vector2d(p.g_r, -p.restitution * v) - xp) -
           (Eigen::Vector2d(p.g_r, v) - xp);
  }
  /// The impact's saltation matrix S = [-e 0; (a+ + e a-) / v  -e].
  [[nodiscard]] Eigen::Matrix2d saltation(double tau, double v) const {
    const double e = p.restitution;
    const double base = p.F * std::cos(p.omega * tau) - p.k * p.g_r;
    const double a_minus = (base - p.c * v) / p.m;
    const double a_plus = (base + p.c * e * v) / p.m;
    Eigen::Matrix2d S;
    S << -e, 0.0, (a_plus + e * a_minus) / v, -e;
    return S;
  }
  /// Newton on the two conditions from the guess (tau, v), central-difference Jacobian of the
  /// closed form; stops at |residual| < 1e-15 (the caller checks the residual).
  [[nodiscard]] Eigen::Vector2d solve(Eigen::Vector2d x) const {
    for (int it = 0; it < 60; ++it) {
      const Eigen::Vector2d r = residual(x(0), x(1));
      if (r.norm() < 1e-15) break;
      Eigen::Matrix2d J;
      for (int j = 0; j < 2; ++j) {
        const double h = 1e-7;
        Eigen::Vector2d xp = x, xm = x;
        xp(j) += h;
        xm(j) -= h;
        J.col(j) = (residual(xp(0), xp(1)) - residual(xm(0), xm(1))) / (2.0 * h);
      }
      x -= J.partialPivLu().solve(r);
    }
    return x;
  }
  /// The orbit's state at t = 0 mod T with the impact phase tau in (0, T).
  [[nodiscard]] Eigen::Vector2d stateAtZero(double tau, double v) const {
    tau = tau - T * std::floor(tau / T);
    const Eigen::Vector2d xh = Eigen::Vector2d(p.g_r, -p.restitution * v) - particular(tau);
    return particular(0.0) + H(T - tau) * xh;
  }
  /// The Floquet multipliers: the eigenvalues of S H(T).
  [[nodiscard]] Eigen::Vector2cd multipliers(double tau, double v) const {
    return Eigen::EigenSolver<Eigen::Matrix2d>(saltation(tau, v) * H(T)).eigenvalues();
  }
};

}  // namespace impactkit::test
