#define BOOST_TEST_MODULE cli.check
#include <boost/test/unit_test.hpp>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <fstream>

#include "cli/cli_runner.hpp"

namespace fs = std::filesystem;
using nlohmann::json;

namespace {
json report(const fs::path& dir) {
  std::ifstream in(dir / "report.json");
  return json::parse(in);
}
const json& byName(const json& r, const std::string& name) {
  for (const auto& c : r["checks"]) {
    if (c["name"] == name) return c;
  }
  throw std::runtime_error("no check " + name);
}
}  // namespace

BOOST_AUTO_TEST_CASE(double_mass_passes_every_check) {
  const fs::path dir =
      fs::temp_directory_path() / ("impactkit_check_dm_" + std::to_string(::getpid()));
  const auto r = impactkit::test::runCli(
      "check --example double-mass --t-end 200 --samples 500 --out '" + dir.string() + "'");
  BOOST_TEST(r.exit_code == 0, r.out << r.err);
  const auto j = report(dir);
  BOOST_TEST(j["system"] == "double-mass");
  BOOST_TEST(j["checks"].size() >= 7u);
  for (const auto& c : j["checks"]) {
    BOOST_TEST(c["status"] == "pass", c["name"] << ": " << c["message"]);
    BOOST_TEST(c.contains("claim"));
    BOOST_TEST(c.contains("figures"));
  }
  BOOST_TEST(fs::exists(dir / "report.md"));
  BOOST_TEST(fs::exists(dir / "observer" / "figure.svg"));
  fs::remove_all(dir);
}

BOOST_AUTO_TEST_CASE(non_monotone_coupled_law_fails_with_exit_1) {
  const fs::path dir =
      fs::temp_directory_path() / ("impactkit_check_nm_" + std::to_string(::getpid()));
  const std::string sys =
      std::string(IMPACTKIT_SOURCE_DIR) + "/tests/data/coupled_nonmonotone.yaml";
  const auto r = impactkit::test::runCli(
      "check --system '" + sys +
      "' --only energy_identity,maximal_monotonicity --samples 2000 --out '" + dir.string() + "'");
  BOOST_TEST(r.exit_code == 1, r.out << r.err);
  const auto j = report(dir);
  BOOST_TEST(j["checks"].size() == 2u);
  BOOST_TEST(byName(j, "energy_identity")["status"] == "pass");  // eq. 15 holds for any law
  BOOST_TEST(byName(j, "maximal_monotonicity")["status"] == "fail");
  BOOST_TEST(byName(j, "maximal_monotonicity")["figures"]["L_S_switched"].get<double>() > 1.0);
  fs::remove_all(dir);
}

BOOST_AUTO_TEST_CASE(a_wedge_corner_master_runs_through_sliding_release) {
  // Regression: a master sliding along one wall of the wedge (docs/examples/coupled-nonmonotone)
  // released with lambda -> 0 and gamma = 0 exactly; CVODE then stopped with CV_ILL_INPUT ("root
  // found at and very near t") and the check exited 3. Proposition 2's trajectories must run.
  const fs::path dir =
      fs::temp_directory_path() / ("impactkit_check_wedge_" + std::to_string(::getpid()));
  const std::string sys =
      std::string(IMPACTKIT_SOURCE_DIR) + "/docs/examples/coupled-nonmonotone.yaml";
  const auto r = impactkit::test::runCli(
      "check --system '" + sys + "' --only proposition2_bounds --out '" + dir.string() + "'");
  BOOST_TEST(r.exit_code != 3, r.out << r.err);
  const auto j = report(dir);
  BOOST_TEST(byName(j, "proposition2_bounds")["status"] != "not_applicable");
  fs::remove_all(dir);
}

BOOST_AUTO_TEST_CASE(bad_input_exit_2) {
  const auto r = impactkit::test::runCli(
      "check --example double-mass --only nonsense --out /tmp/impactkit_check_bad");
  BOOST_TEST(r.exit_code == 2);
  BOOST_TEST(r.err.find("unknown check 'nonsense'") != std::string::npos, r.err);
  const auto t = impactkit::test::runCli(
      "check --example double-mass --t-end -1 --out /tmp/impactkit_check_bad");
  BOOST_TEST(t.exit_code == 2);
  BOOST_TEST(t.err.find("--t-end") != std::string::npos, t.err);
}

BOOST_AUTO_TEST_CASE(theorem1_is_not_applicable_when_a3_fails) {
  // The coupled law is not maximal monotone (A3 fails): Theorem 1 claims nothing there, so its
  // check is not_applicable (exit 0: not a failure), never pass; the assumptions text lists the
  // contacts without a dangling separator.
  const fs::path dir =
      fs::temp_directory_path() / ("impactkit_check_na_" + std::to_string(::getpid()));
  const std::string sys =
      std::string(IMPACTKIT_SOURCE_DIR) + "/tests/data/coupled_nonmonotone.yaml";
  const auto r = impactkit::test::runCli("check --system '" + sys +
                                         "' --only theorem1_ais,assumptions --t-end 20 --samples "
                                         "200 --out '" +
                                         dir.string() + "'");
  BOOST_TEST(r.out.find("theorem1_ais           not_applicable") != std::string::npos, r.out);
  const auto j = report(dir);
  BOOST_TEST(byName(j, "theorem1_ais")["status"] == "not_applicable");
  BOOST_TEST(byName(j, "theorem1_ais")["message"].get<std::string>().find("(A3)") !=
             std::string::npos);
  BOOST_TEST(byName(j, "assumptions")["figures"]["A3"] == 0.0);
  const std::string assumptions = byName(j, "assumptions")["message"];
  BOOST_TEST(assumptions.find("; )") == std::string::npos, assumptions);
  BOOST_TEST(assumptions.find("s)") != std::string::npos, assumptions);
  fs::remove_all(dir);
}
