#define BOOST_TEST_MODULE cli.impact
#include <boost/test/unit_test.hpp>
#include <nlohmann/json.hpp>

#include "cli/cli_runner.hpp"

using impactkit::test::lineCount;
using impactkit::test::runCli;

BOOST_AUTO_TEST_CASE(double_mass_poisson_impact_closed_form) {
  // W = I, M = 2 I: the contacts are independent (G = I/2), so contact 0 with gamma- = -0.5
  // rebounds to 0.8 * 0.5 = 0.4 with Lambda = (1 + 0.8) * 0.5 / G_00 = 1.8 (hand-derived), and
  // contact 1 (separating, gamma- = 0.2) keeps its velocity.
  const auto r = runCli("impact --example double-mass --gamma-minus -0.5,0.2");
  BOOST_TEST_REQUIRE(r.exit_code == 0, r.err);
  const auto j = nlohmann::json::parse(r.out);
  BOOST_TEST(j["law"] == "poisson");
  BOOST_TEST(j["closed"] == nlohmann::json::array({0, 1}));
  BOOST_TEST(double(j["gamma_plus"][0]) == 0.4, boost::test_tools::tolerance(1e-14));
  BOOST_TEST(double(j["gamma_plus"][1]) == 0.2, boost::test_tools::tolerance(1e-14));
  BOOST_TEST(double(j["Lambda"][0]) == 1.8, boost::test_tools::tolerance(1e-14));
  BOOST_TEST(double(j["Lambda_C"][0]) == 1.0, boost::test_tools::tolerance(1e-14));
  BOOST_TEST(double(j["Lambda_E"][0]) == 0.8, boost::test_tools::tolerance(1e-14));
  // T = 1/2 gamma^T G^-1 gamma = gamma^T gamma.
  BOOST_TEST(double(j["T_minus"]) == 0.29, boost::test_tools::tolerance(1e-14));
  BOOST_TEST(double(j["T_plus"]) == 0.2, boost::test_tools::tolerance(1e-14));
  BOOST_TEST(j["kinematically_consistent"] == true);
}

BOOST_AUTO_TEST_CASE(both_spellings_of_negative_vectors_agree) {
  const auto a = runCli("impact --example double-mass --gamma-minus -0.5,-0.25 --law newton");
  const auto b = runCli("impact --example double-mass --gamma-minus=-0.5,-0.25 --law=newton");
  BOOST_TEST_REQUIRE(a.exit_code == 0, a.err);
  BOOST_TEST(a.out == b.out);
  const auto j = nlohmann::json::parse(a.out);
  BOOST_TEST(!j.contains("Lambda_C"));  // Newton has no compression phase
}

BOOST_AUTO_TEST_CASE(closed_subset_and_restitution_override) {
  const auto r =
      runCli("impact --example double-mass --gamma-minus -1,-1 --closed 1 --restitution 0.5,0.25");
  BOOST_TEST_REQUIRE(r.exit_code == 0, r.err);
  const auto j = nlohmann::json::parse(r.out);
  BOOST_TEST(j["closed"] == nlohmann::json::array({1}));
  BOOST_TEST(double(j["gamma_plus"][0]) == -1.0);  // open contact, uncoupled: unchanged
  BOOST_TEST(double(j["gamma_plus"][1]) == 0.25, boost::test_tools::tolerance(1e-14));
  BOOST_TEST(double(j["Lambda"][0]) == 0.0);
}

BOOST_AUTO_TEST_CASE(beam_example_answers) {
  const auto r = runCli("impact --example beam --gamma-minus=-1");
  BOOST_TEST_REQUIRE(r.exit_code == 0, r.err);
  const auto j = nlohmann::json::parse(r.out);
  BOOST_TEST(double(j["gamma_plus"][0]) == 0.7, boost::test_tools::tolerance(1e-13));
}

BOOST_AUTO_TEST_CASE(beam_node_and_stop_options) {
  // The first node of mode 3 sits nearer the clamp: a smaller |v_1(x_c)|, so a larger impulse
  // for the same gamma- (Lambda = -(1 + e) gamma- / G with G = |W|^2 / (rho A l)).
  const auto n2 = nlohmann::json::parse(runCli("impact --example beam --gamma-minus=-1").out);
  const auto n1 = runCli("impact --example beam --node 1 --gamma-minus=-1");
  BOOST_TEST_REQUIRE(n1.exit_code == 0, n1.err);
  const auto j1 = nlohmann::json::parse(n1.out);
  BOOST_TEST(double(j1["Lambda"][0]) > double(n2["Lambda"][0]));
  const auto moving = runCli("impact --example beam --beam-stop moving --gamma-minus=-1");
  BOOST_TEST(moving.exit_code == 0, moving.err);
}

BOOST_AUTO_TEST_CASE(bad_input_is_one_line_and_exit_2) {
  const char* cases[][2] = {
      {"impact --example double-mass --gamma-minus 1,abc", "--gamma-minus"},
      {"impact --example double-mass --gamma-minus 1", "2 contacts"},
      {"impact --example double-mass --gamma-minus 1,1 --closed 5", "--closed"},
      {"impact --example double-mass --gamma-minus 1,1 --restitution 0.5,1.5", "outside [0, 1]"},
      {"impact --example double-mass --gamma-minus 1,1 --law hertz", "hertz"},
      {"impact --example nope --gamma-minus 1,1", "nope"},
      {"impact --system /nonexistent/sys.yaml --gamma-minus 1,1", "/nonexistent/sys.yaml"},
      {"impact --example double-mass", "gamma-minus"},
      {"impact --example double-mass --gamma-minus 1,1 --bogus 3", "bogus"},
      {"frobnicate", "frobnicate"},
  };
  for (const auto& c : cases) {
    const auto r = runCli(c[0]);
    BOOST_TEST(r.exit_code == 2, c[0]);
    BOOST_TEST(lineCount(r.err) == 1, c[0] << " -> " << r.err);
    BOOST_TEST(r.err.find(c[1]) != std::string::npos, c[0] << " -> " << r.err);
    BOOST_TEST(r.out.empty(), c[0]);
  }
}

BOOST_AUTO_TEST_CASE(help_is_complete) {
  const auto r = runCli("impact --help");
  BOOST_TEST(r.exit_code == 0);
  for (const char* opt :
       {"--system", "--example", "--gamma-minus", "--closed", "--law", "--restitution"}) {
    BOOST_TEST(r.out.find(opt) != std::string::npos, opt);
  }
}
