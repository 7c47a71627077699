#include "impactkit/core/model/harmonic_signal.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace impactkit::core {

HarmonicSignal::HarmonicSignal(int dimension, std::vector<Harmonic> terms)
    : dimension_(dimension), terms_(std::move(terms)) {
  for (std::size_t k = 0; k < terms_.size(); ++k) {
    const auto& h = terms_[k];
    if (h.amplitude.size() != dimension_) {
      throw std::invalid_argument("harmonic " + std::to_string(k) + ": amplitude has " +
                                  std::to_string(h.amplitude.size()) + " entries, expected " +
                                  std::to_string(dimension_));
    }
    if (!h.amplitude.allFinite() || !std::isfinite(h.omega) || !std::isfinite(h.phase)) {
      throw std::invalid_argument("harmonic " + std::to_string(k) + ": non-finite entry");
    }
  }
}

void HarmonicSignal::value(double t, Eigen::VectorXd& out) const {
  out.setZero(dimension_);
  for (const auto& h : terms_) out += std::cos(h.omega * t + h.phase) * h.amplitude;
}

void HarmonicSignal::derivative(double t, Eigen::VectorXd& out) const {
  out.setZero(dimension_);
  for (const auto& h : terms_) out -= h.omega * std::sin(h.omega * t + h.phase) * h.amplitude;
}

void HarmonicSignal::secondDerivative(double t, Eigen::VectorXd& out) const {
  out.setZero(dimension_);
  for (const auto& h : terms_) {
    out -= h.omega * h.omega * std::cos(h.omega * t + h.phase) * h.amplitude;
  }
}

Eigen::VectorXd HarmonicSignal::value(double t) const {
  Eigen::VectorXd v;
  value(t, v);
  return v;
}

Eigen::VectorXd HarmonicSignal::derivative(double t) const {
  Eigen::VectorXd v;
  derivative(t, v);
  return v;
}

double HarmonicSignal::bound() const {
  double b = 0.0;
  for (const auto& h : terms_) b += h.amplitude.norm();
  return b;
}

double HarmonicSignal::maxFrequency() const {
  double w = 0.0;
  for (const auto& h : terms_) w = std::max(w, std::abs(h.omega));
  return w;
}

}  // namespace impactkit::core
