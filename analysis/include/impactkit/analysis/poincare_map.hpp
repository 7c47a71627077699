#pragma once
/// \file
/// \brief The stroboscopic Poincare map over k forcing periods, P_k(x) = x(k T) of the master
/// started at x = (q, u) at t = 0 (T = 2 pi / omega, omega the forcing's base frequency), and
/// its Jacobian DP_k(x) = Phi(k T, 0), the fundamental matrix through the impacts
/// (core/tangent/tangent_propagator.hpp). docs/periodic.md.
///
/// The section is t = 0 mod T: since f(t) and r(t) are T-periodic, P_k^n = P_{n k} and a fixed
/// point of P_k is a k T-periodic orbit. The impact map (a section at the impacts of a chosen
/// contact) is impact_map.hpp.

#include <Eigen/Core>

#include "impactkit/core/model/linear_lagrangian_system.hpp"
#include "impactkit/core/tangent/tangent_propagator.hpp"

namespace impactkit::analysis {

/// The largest denominator q tried when looking for the base frequency omega_min / q of which
/// every forcing and gap-offset frequency is an integer multiple.
inline constexpr int kMaxFrequencyDenominator = 12;

/// \brief The base frequency omega of the system's time dependence: every nonzero omega_k of
/// f(t) and r(t) is an integer multiple n_k omega (to `tolerance`, relative), omega the largest
/// such (omega_min / q, q = 1..kMaxFrequencyDenominator). Throws laws::InputError at
/// "poincare.forcing" for a system without a nonzero frequency (autonomous: no stroboscopic
/// map) or with incommensurate frequencies (no common period).
[[nodiscard]] double forcingFrequency(const core::LinearLagrangianSystem& system,
                                      double tolerance = 1e-9);

struct PoincareMapOptions {
  /// k >= 1: the map is over k forcing periods.
  int period_multiple = 1;
  /// Relative tolerance of the commensurability test of forcingFrequency.
  double frequency_tolerance = 1e-9;
  /// The master run and the tangent's flags (grazing_tolerance, ...).
  core::TangentOptions tangent;
};

/// Throws laws::InputError at "poincare.<member>" (and "tangent.<member>") unless usable.
void validatePoincareMapOptions(const PoincareMapOptions& options);

/// \brief P_k and DP_k of one system (kept by reference: it must outlive the map).
class StroboscopicMap {
 public:
  /// Throws laws::InputError (options, forcingFrequency).
  StroboscopicMap(const core::LinearLagrangianSystem& system, PoincareMapOptions options);

  [[nodiscard]] const core::LinearLagrangianSystem& system() const { return *system_; }
  [[nodiscard]] const PoincareMapOptions& options() const { return options_; }
  [[nodiscard]] double omega() const { return omega_; }
  /// T = 2 pi / omega.
  [[nodiscard]] double forcingPeriod() const { return period_; }
  /// k T.
  [[nodiscard]] double mapTime() const { return period_ * options_.period_multiple; }
  /// 2f.
  [[nodiscard]] int dimension() const { return 2 * system_->dofs(); }

  /// P_k(x) alone (the plain master run, no tangent).
  [[nodiscard]] Eigen::VectorXd operator()(const Eigen::VectorXd& x) const;
  /// P_k(x) (result.x1), DP_k(x) (result.Phi) and the events with their tangent flags.
  [[nodiscard]] core::FundamentalMatrixResult evaluate(const Eigen::VectorXd& x) const;

 private:
  const core::LinearLagrangianSystem* system_;
  PoincareMapOptions options_;
  double omega_ = 0.0, period_ = 0.0;
};

}  // namespace impactkit::analysis
