#pragma once
// Private to impactkit::core: what every integrator hands out besides its state, owned once for
// all of them (in the spirit of Siconos' EventsManager, which owns the time schedule of every
// integrator): the schedule of output instants (OutputSchedule) and the passing of new event-log
// entries to RunHooks::on_event (EventPublisher). The event-driven engine (hybrid_engine.cpp)
// integrates to each instant; the time stepper (time_stepping.cpp) samples the step nearest to it.

#include <cstddef>
#include <vector>

#include "impactkit/core/engine/simulation_result.hpp"
#include "impactkit/core/io/event_log.hpp"

namespace impactkit::core::detail {

/// The output instants of a run, in increasing order: the grid k dt_output (k = 0, 1, ...), the
/// extra output times inside (0, t_end), and t_end, merged; an instant in both lists is one
/// instant. The grid is not stored (a run of 1e9 grid instants costs nothing here).
class OutputSchedule {
 public:
  OutputSchedule() = default;
  OutputSchedule(double t_end, double dt_output, const std::vector<double>& extra_times);

  /// The first instant not yet passed (t = 0 before the first advance; t_end once the grid
  /// reaches it, for ever).
  [[nodiscard]] double next() const;
  /// Passes next() (and every extra time equal to it).
  void advance();
  /// Whether `instant` is the run's last one (t_end).
  [[nodiscard]] bool isEnd(double instant) const { return instant >= t_end_; }

 private:
  [[nodiscard]] double grid() const;
  double t_end_ = 0.0;
  double dt_ = 0.0;
  long k_grid_ = 0;
  std::vector<double> extra_;  // sorted, inside (0, t_end)
  std::size_t k_extra_ = 0;    // the first extra time not yet passed
};

/// Passes the entries of an event log to RunHooks::on_event once each, in log order, as the
/// log grows (the master's log) or as a given log is replayed (a slave-only run).
class EventPublisher {
 public:
  /// Passes the entries [published so far, upto) of `log` to on_event (if set).
  void publish(const EventLog& log, std::size_t upto, const EventSink& on_event);

 private:
  std::size_t published_ = 0;
};

}  // namespace impactkit::core::detail
