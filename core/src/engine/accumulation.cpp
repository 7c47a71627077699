#include "impactkit/core/engine/accumulation.hpp"

#include <stdexcept>

namespace impactkit::core {

ImpactSequenceTracker::ImpactSequenceTracker(int contacts)
    : seq_(static_cast<std::size_t>(contacts)) {}

void ImpactSequenceTracker::recordImpact(int contact, double t, double speed) {
  auto& s = seq_.at(static_cast<std::size_t>(contact));
  // A faster impact than the previous one starts a new sequence.
  if (s.length == 0 || speed >= s.last_speed) {
    s.times.clear();
    s.length = 0;
  }
  s.times.push_back(t);
  if (s.times.size() > 3) s.times.erase(s.times.begin());
  s.last_speed = speed;
  ++s.length;
}

void ImpactSequenceTracker::reset(int contact) {
  auto& s = seq_.at(static_cast<std::size_t>(contact));
  s.times.clear();
  s.length = 0;
  s.last_speed = 0.0;
}

int ImpactSequenceTracker::length(int contact) const {
  return seq_.at(static_cast<std::size_t>(contact)).length;
}

double ImpactSequenceTracker::extrapolatedLimit(int contact) const {
  const auto& s = seq_.at(static_cast<std::size_t>(contact));
  if (s.times.empty()) return 0.0;
  if (s.times.size() < 3) return s.times.back();
  const double d1 = s.times[1] - s.times[0];
  const double d2 = s.times[2] - s.times[1];
  if (!(d1 > 0.0) || !(d2 > 0.0)) return s.times.back();
  const double r = d2 / d1;
  if (!(r < 1.0)) return s.times.back();
  return s.times[2] + d2 * r / (1.0 - r);
}

}  // namespace impactkit::core
