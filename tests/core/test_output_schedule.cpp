#define BOOST_TEST_MODULE core.output_schedule
#include <boost/test/unit_test.hpp>

#include <vector>

// core's private schedule of output instants, shared by the event-driven engine and the time
// stepper (core/src/engine/output_schedule.hpp).
#include "../../core/src/engine/output_schedule.hpp"

using impactkit::core::detail::EventPublisher;
using impactkit::core::detail::OutputSchedule;

namespace {
/// Every instant of the schedule, t = 0 to t_end.
std::vector<double> instants(OutputSchedule s) {
  std::vector<double> out;
  for (int guard = 0; guard < 1000; ++guard) {
    const double t = s.next();
    out.push_back(t);
    if (s.isEnd(t)) break;
    s.advance();
  }
  return out;
}
}  // namespace

BOOST_AUTO_TEST_CASE(grid_from_zero_to_t_end) {
  const std::vector<double> expected{0.0, 0.25, 0.5, 0.75, 1.0};
  const auto got = instants(OutputSchedule(1.0, 0.25, {}));
  BOOST_TEST(got == expected, boost::test_tools::per_element());
}

BOOST_AUTO_TEST_CASE(t_end_off_the_grid_is_the_last_instant) {
  const std::vector<double> expected{0.0, 0.25, 0.5, 0.6};
  const auto got = instants(OutputSchedule(0.6, 0.25, {}));
  BOOST_TEST(got == expected, boost::test_tools::per_element());
}

BOOST_AUTO_TEST_CASE(extra_times_merge_once_each_inside_the_run) {
  // Outside (0, t_end) dropped; an extra time on the grid, or given twice, is one instant.
  const std::vector<double> extra{0.375, 0.5, 0.375, -1.0, 0.0, 0.75, 2.0, 0.625};
  const std::vector<double> expected{0.0, 0.25, 0.375, 0.5, 0.625, 0.75};
  const auto got = instants(OutputSchedule(0.75, 0.25, extra));
  BOOST_TEST(got == expected, boost::test_tools::per_element());
}

BOOST_AUTO_TEST_CASE(next_does_not_advance) {
  OutputSchedule s(1.0, 0.5, {0.25});
  BOOST_TEST(s.next() == 0.0);
  BOOST_TEST(s.next() == 0.0);
  s.advance();
  BOOST_TEST(s.next() == 0.25);
  s.advance();
  BOOST_TEST(s.next() == 0.5);
  BOOST_TEST(!s.isEnd(s.next()));
  s.advance();
  BOOST_TEST(s.next() == 1.0);
  BOOST_TEST(s.isEnd(s.next()));
}

BOOST_AUTO_TEST_CASE(publisher_passes_each_entry_once_in_order) {
  using namespace impactkit::core;
  EventLog log(1);
  log.append({0.5, 0, EventKind::Impact, -1.0, 0.5});
  log.append({0.5, 0, EventKind::Close, 0.0, 0.0});
  std::vector<double> seen;
  const EventSink sink = [&](const Event& e) { seen.push_back(e.t); };
  EventPublisher p;
  p.publish(log, 1, sink);
  BOOST_TEST(seen.size() == 1U);
  p.publish(log, log.size(), sink);
  BOOST_TEST(seen.size() == 2U);
  p.publish(log, log.size(), sink);  // nothing new
  BOOST_TEST(seen.size() == 2U);
  p.publish(log, log.size(), nullptr);  // no sink: nothing to call
  BOOST_TEST(seen.size() == 2U);
}
