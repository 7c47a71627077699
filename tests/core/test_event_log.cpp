#define BOOST_TEST_MODULE core.event_log
#include <boost/test/unit_test.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "impactkit/core/io/event_log.hpp"

using namespace impactkit::core;

namespace {
EventLog parse(const std::string& text, int contacts = 2) {
  std::stringstream s(text);
  return EventLog::readCsv(s, contacts, "log.csv");
}
std::string errorOf(const std::string& text) {
  try {
    (void)parse(text);
  } catch (const EventLogError& e) {
    return e.what();
  }
  return "";
}
}  // namespace

BOOST_AUTO_TEST_CASE(chi_follows_definition_2) {
  const EventLog log =
      parse("t,contact,kind\n1.0,0,impact\n2.0,0,accumulation\n2.0,0,close\n3.0,0,open\n");
  BOOST_TEST(!log.chi(0, 0.5));
  BOOST_TEST(log.chi(0, 1.0));  // the impact instant
  BOOST_TEST(!log.chi(0, 1.5));
  BOOST_TEST(log.chi(0, 2.0));
  BOOST_TEST(log.chi(0, 2.5));  // closed interval [2, 3]
  BOOST_TEST(log.chi(0, 3.0));
  BOOST_TEST(!log.chi(0, 3.5));
  BOOST_TEST(!log.chi(1, 2.5));  // other contact untouched
  BOOST_TEST(log.closedAfter(0, 2.0));
  BOOST_TEST(!log.closedAfter(0, 3.0));
  BOOST_TEST(log.countPerContact(EventKind::Impact)[0] == 1);
  BOOST_TEST(std::isnan(log.events().front().gamma_minus));  // not in the file: unknown
}

BOOST_AUTO_TEST_CASE(csv_round_trip_keeps_every_digit) {
  EventLog log(2);
  log.append({0.1 + 0.2, 1, EventKind::Impact, -0.123456789012345678, 0.0987654321});
  log.append({1.0 / 3.0, 0, EventKind::Close, 0.0, 0.0});
  std::stringstream s(log.toCsv());
  const EventLog back = EventLog::readCsv(s, 2, "memory");
  BOOST_REQUIRE_EQUAL(back.size(), 2u);
  BOOST_TEST(back.events()[0].t == 0.1 + 0.2);
  BOOST_TEST(back.events()[0].gamma_minus == -0.123456789012345678);
  BOOST_TEST(back.events()[1].t == 1.0 / 3.0);
  BOOST_TEST((back.events()[1].kind == EventKind::Close));
}

BOOST_AUTO_TEST_CASE(malformed_logs_are_rejected_with_the_line) {
  BOOST_TEST(errorOf("t,contact,kind\n2,0,impact\n1,0,impact\n").find("log.csv:3: time 1 before") ==
             0);
  BOOST_TEST(errorOf("t,contact,kind\n1,5,impact\n").find("log.csv:2: contact 5 does not exist") ==
             0);
  BOOST_TEST(errorOf("t,contact,kind\n1,0,open\n").find("without a preceding close") !=
             std::string::npos);
  BOOST_TEST(errorOf("t,contact,kind\n1,0,close\n2,0,close\n").find("already closed") !=
             std::string::npos);
  BOOST_TEST(errorOf("t,contact,kind\n1,0,bounce\n").find("kind: unknown event kind 'bounce'") !=
             std::string::npos);
  BOOST_TEST(errorOf("t,contact,kind\nx,0,impact\n").find("t: 'x' is not a finite number") !=
             std::string::npos);
  BOOST_TEST(errorOf("time,contact\n").find("header must name") != std::string::npos);
  BOOST_TEST(errorOf("t,contact,kind,speed\n").find("unknown column 'speed'") != std::string::npos);
  BOOST_TEST(errorOf("t,contact,kind\n1,0\n").find("2 fields, the header has 3") !=
             std::string::npos);
  BOOST_TEST(errorOf("").find("empty event log") != std::string::npos);
}

BOOST_AUTO_TEST_CASE(held_closed_from_breaks_a1_by_hand) {
  using impactkit::core::EventKind;
  impactkit::core::EventLog log(2);
  log.append({1.0, 0, EventKind::Close, NAN, NAN});
  log.append({2.0, 0, EventKind::Open, NAN, NAN});
  log.append({2.5, 1, EventKind::Impact, -1.0, 0.5});
  log.append({3.0, 0, EventKind::Close, NAN, NAN});
  log.append({4.0, 0, EventKind::Open, NAN, NAN});
  const auto held = impactkit::core::heldClosedFrom(log, 0, 2.2);
  // Kept: close 1, open 2; added: close 2.2; kept: contact 1's impact; dropped: 3 and 4.
  BOOST_REQUIRE(held.size() == 4u);
  BOOST_TEST(held.events()[2].t == 2.2);
  BOOST_TEST((held.events()[2].kind == EventKind::Close));
  BOOST_TEST(held.events()[3].contact == 1);
  BOOST_TEST(!held.chi(0, 2.1));
  BOOST_TEST(held.chi(0, 100.0));
  // Already closed at t_from: no new Close, and the later Open is gone.
  const auto held2 = impactkit::core::heldClosedFrom(log, 0, 3.5);
  BOOST_TEST(held2.size() == 4u);
  BOOST_TEST(held2.chi(0, 100.0));
  BOOST_CHECK_THROW((void)impactkit::core::heldClosedFrom(log, 2, 1.0),
                    impactkit::core::EventLogError);
}

BOOST_AUTO_TEST_CASE(only_regular_files_of_bounded_size_are_read) {
  auto fileError = [](const std::filesystem::path& p, std::uintmax_t limit) {
    try {
      (void)EventLog::readCsvFile(p, 2, limit);
    } catch (const EventLogError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  const auto dir = std::filesystem::temp_directory_path() / "impactkit_test_event_log_limits";
  std::filesystem::create_directories(dir);
  BOOST_TEST(fileError(dir, EventLog::kMaxEventLogBytes).find("is a directory") !=
             std::string::npos);
  if (std::filesystem::exists("/dev/zero")) {
    BOOST_TEST(fileError("/dev/zero", EventLog::kMaxEventLogBytes).find("not a regular file") !=
               std::string::npos);
  }
  const auto path = dir / "log.csv";
  {
    std::ofstream out(path);
    out << "t,contact,kind\n1,0,impact\n";
  }
  BOOST_TEST(EventLog::readCsvFile(path, 2, 26).size() == 1u);
  BOOST_TEST(fileError(path, 25).find("26 bytes, above the limit of 25 bytes") != std::string::npos,
             fileError(path, 25));
  std::filesystem::remove_all(dir);
}
