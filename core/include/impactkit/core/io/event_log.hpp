#pragma once
/// \file
/// \brief EventLog: the master's collision-time record (impacts, closures, openings,
/// accumulations), the only information passed to the slave (Section 7). The switching
/// functions chi(t) of Definition 2 are read off it.

#include <array>
#include <cstdint>
#include <filesystem>
#include <iosfwd>
#include <stdexcept>
#include <string>
#include <vector>

#include "impactkit/laws/enum_names.hpp"
#include "impactkit/laws/errors.hpp"

namespace impactkit::core {

/// What happened to one contact at one instant.
enum class EventKind {
  Impact,       ///< an impact: g_i = 0 at an isolated instant (chi_i = 1 at that instant)
  Close,        ///< persistent contact begins: chi_i = 1 from here ...
  Open,         ///< ... until here (the contact force reached zero)
  Accumulation  ///< an accumulation point of impacts (Zeno) ended here; a Close follows
};

/// The names of EventKind (laws/enum_names.hpp): the `kind` column of an event log.
constexpr auto enumNames(EventKind) {
  using N = laws::EnumName<EventKind>;
  return std::array{N{EventKind::Impact, "impact"}, N{EventKind::Close, "close"},
                    N{EventKind::Open, "open"}, N{EventKind::Accumulation, "accumulation"}};
}

[[nodiscard]] std::string toString(EventKind kind);
/// "impact" | "close" | "open" | "accumulation"; throws std::invalid_argument otherwise.
[[nodiscard]] EventKind eventKindFromString(const std::string& name);

/// One entry. gamma_minus / gamma_plus are the master's constraint velocity of that contact just
/// before and after (NaN when unknown, e.g. a measured log).
struct Event {
  double t = 0.0;
  int contact = 0;
  EventKind kind = EventKind::Impact;
  double gamma_minus = 0.0;
  double gamma_plus = 0.0;
};

/// Malformed or inconsistent log (a CSV file or appended events): one-line message with the
/// source, line and problem (an InputError without field(): the file and line lead the message).
class EventLogError : public laws::InputError {
 public:
  using laws::InputError::InputError;
};

/// A time-ordered event list for `contacts` contacts. Invariants, checked by append(): times
/// non-decreasing, contacts in 0..m-1, per contact Close and Open alternate starting with Close.
class EventLog {
 public:
  EventLog() = default;
  explicit EventLog(int contacts);

  [[nodiscard]] int contacts() const { return contacts_; }
  [[nodiscard]] const std::vector<Event>& events() const { return events_; }
  [[nodiscard]] std::size_t size() const { return events_.size(); }
  [[nodiscard]] bool empty() const { return events_.empty(); }

  /// Appends; throws EventLogError if an invariant would break.
  void append(const Event& event);

  /// chi_i(t) of Definition 2 as the log states it: 1 at every impact instant of contact i and
  /// on every closed interval [t_close, t_open] of it, 0 elsewhere.
  [[nodiscard]] bool chi(int contact, double t) const;
  /// Whether contact i is persistently closed just after time t (after all events at t).
  [[nodiscard]] bool closedAfter(int contact, double t) const;
  /// Number of entries of a kind for each contact.
  [[nodiscard]] std::vector<long> countPerContact(EventKind kind) const;

  /// CSV "t,contact,kind,gamma_minus,gamma_plus" with a header line, full precision.
  void writeCsv(std::ostream& os) const;
  /// The header line of writeCsv and one event's line of it (each with its newline), for
  /// writers that stream the log as it grows.
  [[nodiscard]] static std::string csvHeader();
  [[nodiscard]] static std::string csvLine(const Event& event);
  [[nodiscard]] std::string toCsv() const;
  /// Reads a CSV with header "t,contact,kind" and optionally gamma_minus,gamma_plus. Validates
  /// (sorted times, known contacts and kinds, consistent close/open pairs); throws
  /// EventLogError "<source>:<line>: <problem>".
  [[nodiscard]] static EventLog readCsv(std::istream& is, int contacts, const std::string& source);
  /// The largest event-log file read (256 MiB, about 5 million events of a written log).
  static constexpr std::uintmax_t kMaxEventLogBytes = std::uintmax_t{256} << 20;
  /// readCsv on a file; a missing file, a directory, a non-regular file (device, FIFO) or one
  /// larger than max_bytes is refused before parsing (EventLogError).
  [[nodiscard]] static EventLog readCsvFile(const std::filesystem::path& path, int contacts,
                                            std::uintmax_t max_bytes = kMaxEventLogBytes);

 private:
  int contacts_ = 0;
  std::vector<Event> events_;
  std::vector<bool> closed_;  // per contact: closed after the last appended event
};

/// The log with `contact` held closed for ever from t_from on (a Close at t_from unless it is
/// already closed there, and none of its later events): a chi that breaks Assumption A1 (the
/// negative control of Theorem 1, eq. 40).
[[nodiscard]] EventLog heldClosedFrom(const EventLog& log, int contact, double t_from);

}  // namespace impactkit::core
