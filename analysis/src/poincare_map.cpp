#include "impactkit/analysis/poincare_map.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include "impactkit/core/engine/master_simulation.hpp"
#include "impactkit/laws/errors.hpp"

namespace impactkit::analysis {

namespace {

void collect(const core::HarmonicSignal& s, std::vector<double>& out) {
  for (const auto& h : s.terms())
    if (h.omega != 0.0 && h.amplitude.cwiseAbs().maxCoeff() > 0.0) out.push_back(std::abs(h.omega));
}

}  // namespace

double forcingFrequency(const core::LinearLagrangianSystem& system, double tolerance) {
  if (!std::isfinite(tolerance) || !(tolerance > 0.0) || tolerance >= 0.5)
    throw laws::InputError("poincare.frequency_tolerance", "must be a finite number in (0, 0.5)");
  std::vector<double> w;
  collect(system.forcing(), w);
  collect(system.gapOffset(), w);
  if (w.empty())
    throw laws::InputError("poincare.forcing",
                           "the system has no periodic forcing or gap offset (every frequency is "
                           "0): a stroboscopic map needs a forcing period");
  const double w_min = *std::min_element(w.begin(), w.end());
  for (int q = 1; q <= kMaxFrequencyDenominator; ++q) {
    const double base = w_min / q;
    const bool all = std::all_of(w.begin(), w.end(), [&](double wk) {
      const double n = wk / base;
      return std::abs(n - std::round(n)) <= tolerance * n;
    });
    if (all) return base;
  }
  std::string list;
  for (double wk : w) list += (list.empty() ? "" : ", ") + std::to_string(wk);
  throw laws::InputError("poincare.forcing",
                         "the forcing and gap-offset frequencies (" + list +
                             " rad/s) are incommensurate (no common period with a denominator <= " +
                             std::to_string(kMaxFrequencyDenominator) +
                             "): the system is not periodic in time");
}

void validatePoincareMapOptions(const PoincareMapOptions& options) {
  if (options.period_multiple < 1)
    throw laws::InputError("poincare.period_multiple", "must be an integer >= 1");
  if (!std::isfinite(options.frequency_tolerance) || !(options.frequency_tolerance > 0.0) ||
      options.frequency_tolerance >= 0.5)
    throw laws::InputError("poincare.frequency_tolerance", "must be a finite number in (0, 0.5)");
  core::validateTangentOptions(options.tangent);
}

StroboscopicMap::StroboscopicMap(const core::LinearLagrangianSystem& system,
                                 PoincareMapOptions options)
    : system_(&system), options_(std::move(options)) {
  validatePoincareMapOptions(options_);
  omega_ = forcingFrequency(system, options_.frequency_tolerance);
  period_ = 2.0 * std::numbers::pi / omega_;
}

Eigen::VectorXd StroboscopicMap::operator()(const Eigen::VectorXd& x) const {
  if (x.size() != dimension())
    throw laws::InputError("poincare.x", "has " + std::to_string(x.size()) + " entries, expected " +
                                             std::to_string(dimension()) + " (q, u)");
  const int f = system_->dofs();
  core::SimulationOptions o = options_.tangent.simulation;
  o.dt_output = mapTime();
  const core::SimulationResult r =
      core::simulateMaster(*system_, core::InitialState{x.head(f), x.tail(f)}, mapTime(), o);
  Eigen::VectorXd x1(2 * f);
  x1 << r.final_state.q_m, r.final_state.u_m;
  return x1;
}

core::FundamentalMatrixResult StroboscopicMap::evaluate(const Eigen::VectorXd& x) const {
  if (x.size() != dimension())
    throw laws::InputError("poincare.x", "has " + std::to_string(x.size()) + " entries, expected " +
                                             std::to_string(dimension()) + " (q, u)");
  return core::fundamentalMatrix(*system_, x, 0.0, mapTime(), options_.tangent);
}

}  // namespace impactkit::analysis
