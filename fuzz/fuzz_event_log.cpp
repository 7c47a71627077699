// libFuzzer target: the event-log CSV reader (core/event_log.hpp), the input of
// `impactkit observe --events`. The first byte chooses the number of contacts (a digit d: d mod 5,
// any other byte b: b mod 5), the rest is the CSV text; the seeds in corpus/event_log are "2\n"
// followed by an events.csv of the double-mass example. Every input must end in a log or in an
// EventLogError; a log that was read must survive a write/read round trip unchanged (the writer's
// full precision is the reader's input format), and the queries on it (chi of Definition 2,
// closedAfter, heldClosedFrom) must not fail. Anything else (another exception, a crash, a leak,
// undefined behaviour) is a bug.

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <sstream>
#include <string>

#include "impactkit/core/io/event_log.hpp"

namespace {

bool sameNumber(double a, double b) {
  return (std::isnan(a) && std::isnan(b)) || a == b;
}

bool sameEvents(const impactkit::core::EventLog& a, const impactkit::core::EventLog& b) {
  if (a.contacts() != b.contacts() || a.size() != b.size()) return false;
  for (std::size_t k = 0; k < a.size(); ++k) {
    const auto& x = a.events()[k];
    const auto& y = b.events()[k];
    if (x.t != y.t || x.contact != y.contact || x.kind != y.kind ||
        !sameNumber(x.gamma_minus, y.gamma_minus) || !sameNumber(x.gamma_plus, y.gamma_plus)) {
      return false;
    }
  }
  return true;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using impactkit::core::EventLog;
  if (size == 0) return 0;
  const int first = data[0];
  const int contacts = (first >= '0' && first <= '9' ? first - '0' : first) % 5;
  std::istringstream in(std::string(reinterpret_cast<const char*>(data) + 1, size - 1));
  EventLog log;
  try {
    log = EventLog::readCsv(in, contacts, "fuzz.csv");
  } catch (const impactkit::core::EventLogError&) {
    return 0;
  }
  // Round trip: what the writer writes, the reader reads back to the same events.
  std::istringstream again(log.toCsv());
  const EventLog reread = EventLog::readCsv(again, contacts, "roundtrip.csv");
  if (!sameEvents(log, reread)) std::abort();
  // The queries the slave and the negative control make on a valid log.
  for (const auto& e : log.events()) {
    (void)log.chi(e.contact, e.t);
    (void)log.closedAfter(e.contact, e.t);
  }
  (void)log.countPerContact(impactkit::core::EventKind::Impact);
  if (contacts > 0 && !log.empty()) {
    const double t_mid = log.events()[log.size() / 2].t;
    const EventLog held = impactkit::core::heldClosedFrom(log, 0, t_mid);
    if (!held.closedAfter(0, t_mid)) std::abort();
  }
  return 0;
}
