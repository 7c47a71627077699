// `impactkit certify` end to end: the real executable on the double-mass example and on a
// coupled system file, report.json read back and compared with closed forms; bad input exits 2.
#define BOOST_TEST_MODULE cli.certify
#include <boost/test/unit_test.hpp>

#include <sys/wait.h>
#include <unistd.h>

#include <Eigen/Cholesky>
#include <Eigen/SVD>
#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include "scratch_path.hpp"

namespace fs = std::filesystem;

namespace {

struct Run {
  int exit_code;
  std::string out;
  std::string err;
};

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

fs::path scratch(const std::string& name) {
  return impactkit::test::scratchPath("certify_cli", name, impactkit::test::Scratch::Created);
}

Run run(const std::string& args, const fs::path& dir) {
  const std::string cmd = std::string("'") + IMPACTKIT_CLI + "' certify " + args + " > '" +
                          (dir / "stdout").string() + "' 2> '" + (dir / "stderr").string() + "'";
  const int status = std::system(cmd.c_str());
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, slurp(dir / "stdout"),
          slurp(dir / "stderr")};
}

// Normalised coupling 0.8 between two contacts, f = 3 > m = 2, M = I: G = W^T W.
const char* kCoupledSystem = R"(name: coupled-pair
M: [[1, 0, 0], [0, 1, 0], [0, 0, 1]]
C: [[0.1, 0, 0], [0, 0.1, 0], [0, 0, 0.1]]
K: [[1, 0, 0], [0, 1, 0], [0, 0, 1]]
W: [[1, 0.8], [0, 0.6], [0, 0]]
g_r: [-1, -1]
impact_law: {type: newton, restitution: [0.9, 0.1]}
)";

}  // namespace

BOOST_AUTO_TEST_CASE(double_mass_report) {
  const fs::path dir = scratch("double_mass");
  const Run r = run(
      "--example double-mass --samples 3000 --seed 5 --out '" + (dir / "out").string() + "'", dir);
  BOOST_TEST(r.exit_code == 0, r.err);
  BOOST_TEST(r.out.rfind("monotone L_S=1 ", 0) == 0u, r.out);
  BOOST_TEST(std::count(r.out.begin(), r.out.end(), '\n') == 1);
  const auto j = nlohmann::json::parse(slurp(dir / "out" / "report.json"));
  // Double mass: M = 2 I, W = I, so G = I / 2 is diagonal and the switched domain gives
  // L_S = L_Z = 1 exactly (closed form: the no-impulse piece is the identity, the others
  // have norm max(1, eps_i)).
  BOOST_TEST(j.at("verdict") == "monotone");
  BOOST_TEST(j.at("L_S").get<double>() == 1.0, boost::test_tools::tolerance(1e-12));
  BOOST_TEST(j.at("L_Z").get<double>() == 1.0, boost::test_tools::tolerance(1e-12));
  BOOST_TEST(j.at("worst_piece").is_string());
  BOOST_TEST(j.at("sampled_max_ratio_S").get<double>() <= 1.0 + 1e-9);
  BOOST_TEST(j.at("sampled_max_ratio_Z").get<double>() <= 1.0 + 1e-9);
  BOOST_TEST(j.at("sampled_max_monotonicity").get<double>() <= 1e-9);
  BOOST_TEST(j.at("counterexample").is_null());
  BOOST_TEST(j.at("margin").is_null());
  BOOST_TEST(j.at("samples") == 3000);
  BOOST_TEST(j.at("seed") == 5);
  BOOST_TEST(j.at("domain") == "switched");
  BOOST_TEST(j.at("law") == "poisson");
  BOOST_TEST(j.at("restitution") == nlohmann::json::array({0.8, 0.8}));
  BOOST_TEST(j.at("agree") == true);
  const std::string md = slurp(dir / "out" / "report.md");
  BOOST_TEST(md.find("Verdict: maximal monotone") != std::string::npos);
  BOOST_TEST(md.find("seed 5") != std::string::npos);
  fs::remove_all(dir);
}

BOOST_AUTO_TEST_CASE(coupled_counterexample_margin_and_sweep) {
  const fs::path dir = scratch("coupled");
  { std::ofstream(dir / "coupled.yaml") << kCoupledSystem; }
  const Run r = run("--system '" + (dir / "coupled.yaml").string() +
                        "' --samples 20000 --margin --sweep --sweep-resolution 11 --out '" +
                        (dir / "out").string() + "'",
                    dir);
  BOOST_REQUIRE_MESSAGE(r.exit_code == 0, r.err);
  BOOST_TEST(r.out.rfind("not_monotone", 0) == 0u, r.out);
  const auto j = nlohmann::json::parse(slurp(dir / "out" / "report.json"));
  // Closed form (Newton, m = 2, switched, J = all): L_S = max(1, ||L^-1 E L||_2), G = L L^T.
  Eigen::Matrix2d G;
  G << 1.0, 0.8, 0.8, 1.0;
  const Eigen::Matrix2d L = Eigen::LLT<Eigen::Matrix2d>(G).matrixL();
  const Eigen::Matrix2d E = Eigen::Vector2d(0.9, 0.1).asDiagonal();
  const Eigen::Matrix2d N = L.triangularView<Eigen::Lower>().solve(E * L);
  const double expected = Eigen::JacobiSVD<Eigen::Matrix2d>(N).singularValues()(0);
  BOOST_TEST(j.at("verdict") == "not_monotone");
  BOOST_TEST(j.at("law") == "newton");
  BOOST_TEST(j.at("L_S").get<double>() == expected, boost::test_tools::tolerance(1e-10));
  // f = 3 > m = 2: Proposition 1 predicts L_Z = max(1, L_S).
  BOOST_TEST(j.at("L_Z").get<double>() == expected, boost::test_tools::tolerance(1e-10));
  BOOST_TEST(j.at("normalised_coupling").get<double>() == 0.8, boost::test_tools::tolerance(1e-12));
  const auto& ce = j.at("counterexample");
  BOOST_REQUIRE(ce.is_object());
  BOOST_TEST(ce.at("gamma1_minus").size() == 2u);
  BOOST_TEST(ce.at("gamma2_minus").size() == 2u);
  BOOST_TEST(ce.at("ratio").get<double>() > 1.0);
  BOOST_TEST(ce.at("product").get<double>() > 0.0);
  const auto& margin = j.at("margin");
  BOOST_REQUIRE(margin.is_object());
  BOOST_TEST(margin.at("direction") == "to_monotone");
  BOOST_TEST(margin.at("found") == true);
  BOOST_TEST(margin.at("L_S_at_restitution").get<double>() <= 1.0 + 1e-9);
  BOOST_TEST(j.at("agree") == true);
  // The sweep: 11 x 11 points, the diagonal (equal restitution) monotone.
  std::istringstream csv(slurp(dir / "out" / "sweep.csv"));
  std::string line;
  std::getline(csv, line);
  BOOST_TEST(line == "eps1,eps2,L_S,monotone");
  int points = 0, diagonal_monotone = 0;
  while (std::getline(csv, line)) {
    if (line.empty()) continue;
    ++points;
    double e1 = 0, e2 = 0, ls = 0;
    int mono = 0;
    char c = 0;
    std::istringstream(line) >> e1 >> c >> e2 >> c >> ls >> c >> mono;
    if (e1 == e2) diagonal_monotone += mono;
  }
  BOOST_TEST(points == 121);
  BOOST_TEST(diagonal_monotone == 11);
  BOOST_TEST(fs::file_size(dir / "out" / "sweep.png") > 0u);
  BOOST_TEST(fs::file_size(dir / "out" / "sweep.svg") > 0u);
  BOOST_TEST(slurp(dir / "out" / "report.md").find("Counterexample") != std::string::npos);
  fs::remove_all(dir);
}

BOOST_AUTO_TEST_CASE(bad_input_exits_2) {
  const fs::path dir = scratch("bad");
  const std::string out = " --out '" + (dir / "out").string() + "'";
  for (const std::string& args :
       {std::string("--example double-mass --restitution 1.5,0.2") + out,
        std::string("--example double-mass --restitution 0.5") + out,
        std::string("--example double-mass --domain sideways") + out,
        std::string("--example double-mass --law hooke") + out,
        std::string("--example double-mass --closed 0,7") + out,
        std::string("--example double-mass --closed 0 --all-subsets") + out,
        std::string("--example beam --sweep") + out, std::string("--example double-mass"),
        std::string("--example nowhere") + out}) {
    const Run r = run(args, dir);
    BOOST_TEST(r.exit_code == 2, args);
    BOOST_TEST(std::count(r.err.begin(), r.err.end(), '\n') == 1, r.err);
  }
  fs::remove_all(dir.parent_path());
}
