#include "engine/output_schedule.hpp"

#include <algorithm>

namespace impactkit::core::detail {

OutputSchedule::OutputSchedule(double t_end, double dt_output,
                               const std::vector<double>& extra_times)
    : t_end_(t_end), dt_(dt_output) {
  for (double te : extra_times) {
    if (te > 0.0 && te < t_end) extra_.push_back(te);
  }
  std::sort(extra_.begin(), extra_.end());
}

double OutputSchedule::grid() const {
  return std::min(t_end_, static_cast<double>(k_grid_) * dt_);
}

double OutputSchedule::next() const {
  const double g = grid();
  if (k_extra_ < extra_.size() && extra_[k_extra_] < g) return extra_[k_extra_];
  return g;
}

void OutputSchedule::advance() {
  const double passed = next();
  if (passed >= grid()) ++k_grid_;
  while (k_extra_ < extra_.size() && extra_[k_extra_] <= passed) ++k_extra_;
}

void EventPublisher::publish(const EventLog& log, std::size_t upto, const EventSink& on_event) {
  if (on_event) {
    const auto& ev = log.events();
    for (std::size_t k = published_; k < upto; ++k) on_event(ev[k]);
  }
  published_ = upto;
}

}  // namespace impactkit::core::detail
