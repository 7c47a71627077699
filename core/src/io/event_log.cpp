#include "impactkit/core/io/event_log.hpp"

#include "impactkit/core/io/system_file.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <iomanip>
#include <limits>
#include <sstream>

namespace impactkit::core {

std::string toString(EventKind kind) {
  return std::string(laws::enumName(kind, "?"));
}

EventKind eventKindFromString(const std::string& name) {
  return laws::enumFromName<EventKind>(name, "event kind");
}

EventLog::EventLog(int contacts)
    : contacts_(contacts), closed_(static_cast<std::size_t>(contacts)) {
  if (contacts < 0) throw EventLogError("event log: negative number of contacts");
}

void EventLog::append(const Event& e) {
  if (!std::isfinite(e.t)) throw EventLogError("event log: non-finite time");
  if (e.contact < 0 || e.contact >= contacts_) {
    throw EventLogError("event log: contact " + std::to_string(e.contact) + " does not exist (" +
                        (contacts_ == 0 ? std::string("the system has no contacts")
                                        : "contacts are 0.." + std::to_string(contacts_ - 1)) +
                        ")");
  }
  if (!events_.empty() && e.t < events_.back().t) {
    std::ostringstream os;
    os << std::setprecision(17) << "event log: time " << e.t << " before the previous event at "
       << events_.back().t << " (times must be non-decreasing)";
    throw EventLogError(os.str());
  }
  const auto c = static_cast<std::size_t>(e.contact);
  if (e.kind == EventKind::Close) {
    if (closed_[c]) {
      throw EventLogError("event log: contact " + std::to_string(e.contact) +
                          " closes at t = " + std::to_string(e.t) + " while already closed");
    }
    closed_[c] = true;
  } else if (e.kind == EventKind::Open) {
    if (!closed_[c]) {
      throw EventLogError("event log: contact " + std::to_string(e.contact) +
                          " opens at t = " + std::to_string(e.t) + " without a preceding close");
    }
    closed_[c] = false;
  }
  events_.push_back(e);
}

bool EventLog::closedAfter(int contact, double t) const {
  bool closed = false;
  for (const auto& e : events_) {
    if (e.t > t) break;
    if (e.contact != contact) continue;
    if (e.kind == EventKind::Close) closed = true;
    if (e.kind == EventKind::Open) closed = false;
  }
  return closed;
}

bool EventLog::chi(int contact, double t) const {
  bool closed_before = false;  // state on the open interval just before t
  for (const auto& e : events_) {
    if (e.t > t) break;
    if (e.contact != contact) continue;
    if (e.t == t) return true;  // any event of the contact at t: g_i(t) = 0
    if (e.kind == EventKind::Close) closed_before = true;
    if (e.kind == EventKind::Open) closed_before = false;
  }
  return closed_before;
}

std::vector<long> EventLog::countPerContact(EventKind kind) const {
  std::vector<long> n(static_cast<std::size_t>(contacts_), 0);
  for (const auto& e : events_) {
    if (e.kind == kind) ++n[static_cast<std::size_t>(e.contact)];
  }
  return n;
}

std::string EventLog::csvHeader() {
  return "t,contact,kind,gamma_minus,gamma_plus\n";
}

std::string EventLog::csvLine(const Event& e) {
  std::ostringstream os;
  os << std::setprecision(17) << e.t << ',' << e.contact << ',' << toString(e.kind) << ','
     << e.gamma_minus << ',' << e.gamma_plus << '\n';
  return os.str();
}

void EventLog::writeCsv(std::ostream& os) const {
  os << csvHeader();
  for (const auto& e : events_) os << csvLine(e);
}

std::string EventLog::toCsv() const {
  std::ostringstream os;
  writeCsv(os);
  return os.str();
}

namespace {

std::vector<std::string> splitCsvLine(const std::string& line) {
  std::vector<std::string> out;
  std::string item;
  std::istringstream is(line);
  while (std::getline(is, item, ',')) {
    const auto b = item.find_first_not_of(" \t\r");
    const auto e = item.find_last_not_of(" \t\r");
    out.push_back(b == std::string::npos ? std::string() : item.substr(b, e - b + 1));
  }
  if (!line.empty() && line.back() == ',') out.emplace_back();
  return out;
}

double parseDouble(const std::string& s, bool& ok) {
  if (s == "nan" || s == "NaN") {
    ok = true;
    return std::numeric_limits<double>::quiet_NaN();
  }
  double v = 0.0;
  const char* first = s.data();
  if (!s.empty() && s[0] == '+') ++first;
  const auto [p, ec] = std::from_chars(first, s.data() + s.size(), v);
  ok = !s.empty() && ec == std::errc() && p == s.data() + s.size();
  return v;
}

}  // namespace

EventLog EventLog::readCsv(std::istream& is, int contacts, const std::string& source) {
  EventLog log(contacts);
  std::string line;
  int lineno = 0;
  int col_t = -1, col_c = -1, col_k = -1, col_gm = -1, col_gp = -1;
  std::size_t columns = 0;
  auto fail = [&](const std::string& msg) {
    throw EventLogError(source + ":" + std::to_string(lineno) + ": " + msg);
  };
  bool header_seen = false;
  while (std::getline(is, line)) {
    ++lineno;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty() || line[0] == '#') continue;
    const auto cells = splitCsvLine(line);
    if (!header_seen) {
      for (std::size_t i = 0; i < cells.size(); ++i) {
        const int ii = static_cast<int>(i);
        if (cells[i] == "t" || cells[i] == "time")
          col_t = ii;
        else if (cells[i] == "contact")
          col_c = ii;
        else if (cells[i] == "kind")
          col_k = ii;
        else if (cells[i] == "gamma_minus")
          col_gm = ii;
        else if (cells[i] == "gamma_plus")
          col_gp = ii;
        else
          fail("unknown column '" + cells[i] +
               "' (expected t,contact,kind[,gamma_minus,gamma_plus])");
      }
      if (col_t < 0 || col_c < 0 || col_k < 0) fail("header must name the columns t,contact,kind");
      columns = cells.size();
      header_seen = true;
      continue;
    }
    if (cells.size() != columns) {
      fail(std::to_string(cells.size()) + " fields, the header has " + std::to_string(columns));
    }
    Event e;
    bool ok = false;
    e.t = parseDouble(cells[static_cast<std::size_t>(col_t)], ok);
    if (!ok || !std::isfinite(e.t))
      fail("t: '" + cells[static_cast<std::size_t>(col_t)] + "' is not a finite number");
    const std::string& cs = cells[static_cast<std::size_t>(col_c)];
    const auto [p, ec] = std::from_chars(cs.data(), cs.data() + cs.size(), e.contact);
    if (cs.empty() || ec != std::errc() || p != cs.data() + cs.size()) {
      fail("contact: '" + cs + "' is not an integer");
    }
    try {
      e.kind = eventKindFromString(cells[static_cast<std::size_t>(col_k)]);
    } catch (const std::invalid_argument& ex) {
      fail(std::string("kind: ") + ex.what());
    }
    const double nan = std::numeric_limits<double>::quiet_NaN();
    e.gamma_minus = nan;
    e.gamma_plus = nan;
    if (col_gm >= 0) {
      e.gamma_minus = parseDouble(cells[static_cast<std::size_t>(col_gm)], ok);
      if (!ok) fail("gamma_minus: not a number");
    }
    if (col_gp >= 0) {
      e.gamma_plus = parseDouble(cells[static_cast<std::size_t>(col_gp)], ok);
      if (!ok) fail("gamma_plus: not a number");
    }
    try {
      log.append(e);
    } catch (const EventLogError& ex) {
      std::string msg = ex.what();
      const std::string prefix = "event log: ";
      if (msg.rfind(prefix, 0) == 0) msg = msg.substr(prefix.size());
      fail(msg);
    }
  }
  if (!header_seen) throw EventLogError(source + ": empty event log (no header line)");
  return log;
}

EventLog EventLog::readCsvFile(const std::filesystem::path& path, int contacts,
                               std::uintmax_t max_bytes) {
  std::string text;
  try {
    text = readBoundedFile(path, max_bytes, "the event log", "EventLog::kMaxEventLogBytes");
  } catch (const std::runtime_error& e) {
    throw EventLogError(e.what());
  }
  std::istringstream is(text);
  return readCsv(is, contacts, path.string());
}

EventLog heldClosedFrom(const EventLog& log, int contact, double t_from) {
  if (contact < 0 || contact >= log.contacts()) {
    throw EventLogError("held-closed contact " + std::to_string(contact) + " does not exist");
  }
  EventLog out(log.contacts());
  bool inserted = log.closedAfter(contact, t_from);
  for (const auto& e : log.events()) {
    if (!inserted && e.t > t_from) {
      out.append({t_from, contact, EventKind::Close, NAN, NAN});
      inserted = true;
    }
    if (e.contact == contact && e.t > t_from) continue;
    out.append(e);
  }
  if (!inserted) out.append({t_from, contact, EventKind::Close, NAN, NAN});
  return out;
}

}  // namespace impactkit::core
