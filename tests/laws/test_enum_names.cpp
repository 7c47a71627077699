/// \file
/// \brief Tests of the enum-name facility (enum_names.hpp): both directions over every row of the
/// laws tables, the fallback name, the generated "known: ..." list and the error's wording.
#define BOOST_TEST_MODULE laws.enum_names
#include <boost/test/unit_test.hpp>

#include <stdexcept>
#include <string>

#include "impactkit/laws/constraint_kind.hpp"
#include "impactkit/laws/enum_names.hpp"
#include "impactkit/laws/impact_law.hpp"
#include "impactkit/laws/lcp.hpp"

namespace laws = impactkit::laws;

namespace {

template <class E>
void checkRoundTrip() {
  for (const auto& row : enumNames(E{})) {
    BOOST_TEST(laws::enumName(row.value) == row.name);
    const auto back = laws::findEnum<E>(row.name);
    BOOST_TEST_REQUIRE(back.has_value());
    BOOST_TEST(static_cast<int>(*back) == static_cast<int>(row.value));
    BOOST_TEST(static_cast<int>(laws::enumFromName<E>(row.name, "thing")) ==
               static_cast<int>(row.value));
  }
}

std::string messageOf(std::string_view text, std::string_view field) {
  try {
    (void)laws::enumFromName<laws::LcpMethod>(text, "LCP method", field);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

}  // namespace

BOOST_AUTO_TEST_CASE(every_row_round_trips) {
  checkRoundTrip<laws::LcpMethod>();
  checkRoundTrip<laws::ImpactLawKind>();
  checkRoundTrip<laws::ConstraintKind>();
}

BOOST_AUTO_TEST_CASE(names_are_the_public_to_string) {
  BOOST_TEST(laws::toString(laws::LcpMethod::PrincipalPivoting) == "principal-pivoting");
  BOOST_TEST(laws::toString(laws::ConstraintKind::SwitchedKinematic) == "switched-kinematic");
  BOOST_TEST(laws::toString(laws::ImpactLawKind::Newton) == "newton");
  static_assert(laws::enumName(laws::LcpMethod::Enumeration) == "enumeration");
}

BOOST_AUTO_TEST_CASE(unlisted_value_gives_the_fallback) {
  const auto bogus = static_cast<laws::ConstraintKind>(17);
  BOOST_TEST(laws::enumName(bogus) == "unknown");
  BOOST_TEST(laws::enumName(bogus, "?") == "?");
  BOOST_TEST(laws::toString(bogus) == "unknown");
}

BOOST_AUTO_TEST_CASE(lookup_is_exact) {
  BOOST_TEST(!laws::findEnum<laws::ImpactLawKind>("Newton").has_value());
  BOOST_TEST(!laws::findEnum<laws::ImpactLawKind>("").has_value());
  BOOST_TEST(!laws::findEnum<laws::ImpactLawKind>("newton ").has_value());
}

BOOST_AUTO_TEST_CASE(known_list_is_generated_from_the_table) {
  BOOST_TEST(laws::enumNameList<laws::LcpMethod>() == "automatic, enumeration, principal-pivoting");
  BOOST_TEST(laws::enumNameList<laws::ImpactLawKind>(", ", " or ") == "newton or poisson");
  BOOST_TEST(laws::enumNameList<laws::ConstraintKind>(", ", " or ") ==
             "kinematic, switched-kinematic or geometric");
}

BOOST_AUTO_TEST_CASE(error_names_field_value_and_known_names) {
  BOOST_TEST(messageOf("lemke", "") ==
             "unknown LCP method 'lemke' (known: automatic, enumeration, principal-pivoting)");
  BOOST_TEST(messageOf("lemke", "lcp.method") ==
             "lcp.method: unknown LCP method 'lemke' (known: automatic, enumeration, "
             "principal-pivoting)");
}
