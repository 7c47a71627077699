// The restitution sweep against the Newton closed form at every grid point, the contact-swap
// symmetry, the paper's remark after Definition 3, and the files it writes.
#define BOOST_TEST_MODULE proofs_checks.restitution_sweep
#include <boost/test/unit_test.hpp>

#include <unistd.h>
#include <Eigen/Cholesky>
#include <Eigen/SVD>
#include <atomic>
#include <filesystem>

#include "impactkit/proofs_checks/restitution_sweep.hpp"
#include "impactkit/proofs_checks/study_interrupted.hpp"

namespace pc = impactkit::proofs_checks;
namespace laws = impactkit::laws;
using Eigen::MatrixXd;
using Eigen::VectorXd;

namespace {

MatrixXd coupled(double c) {
  return (MatrixXd(2, 2) << 1.0, c, c, 1.0).finished();
}

pc::CertificationProblem problem(double c, laws::ImpactLawKind kind) {
  return pc::CertificationProblem(MatrixXd::Identity(2, 2),
                                  MatrixXd(Eigen::LLT<MatrixXd>(coupled(c)).matrixU()),
                                  laws::ImpactLaw{kind, VectorXd::Constant(2, 0.5)},
                                  pc::CertificationDomain::Switched, {laws::ContactSet::all(2)});
}

pc::RestitutionSweep sweep(const pc::CertificationProblem& p, int n) {
  pc::SweepOptions o;
  o.resolution = n;
  return pc::sweepRestitution(p, o);
}

}  // namespace

// Newton, m = 2, switched: L_S = max(1, ||L^-1 E L||_2) (derived in test_exact_certificate).
BOOST_AUTO_TEST_CASE(newton_sweep_matches_closed_form) {
  const auto s = sweep(problem(0.8, laws::ImpactLawKind::Newton), 21);
  const Eigen::LLT<MatrixXd> llt(coupled(0.8));
  const MatrixXd L = llt.matrixL();
  for (int i = 0; i < s.resolution; ++i) {
    for (int j = 0; j < s.resolution; ++j) {
      const MatrixXd E = VectorXd((VectorXd(2) << s.eps(i), s.eps(j)).finished()).asDiagonal();
      const MatrixXd N = L.triangularView<Eigen::Lower>().solve(E * L);
      const double expected = std::max(1.0, Eigen::JacobiSVD<MatrixXd>(N).singularValues()(0));
      BOOST_TEST(s.L_S(j, i) == expected, boost::test_tools::tolerance(1e-12));
    }
  }
}

// G is symmetric under swapping the contacts, so L_S(e1, e2) = L_S(e2, e1); equal coefficients
// are monotone; small coefficients are monotone; strongly different ones are not.
BOOST_AUTO_TEST_CASE(poisson_sweep_shows_the_papers_remark) {
  const auto s = sweep(problem(0.8, laws::ImpactLawKind::Poisson), 21);
  for (int i = 0; i < s.resolution; ++i) {
    BOOST_TEST(s.L_S(i, i) <= 1.0 + 1e-9);
    for (int j = 0; j < s.resolution; ++j) {
      BOOST_TEST(s.L_S(j, i) == s.L_S(i, j), boost::test_tools::tolerance(1e-10));
    }
  }
  BOOST_TEST(s.L_S(1, 0) <= 1.0 + 1e-9);  // (0, 0.05): small and close
  BOOST_TEST(s.L_S(2, 18) > 1.0 + 1e-6);  // (0.9, 0.1): far apart, coupling 0.8
  BOOST_TEST(s.monotone_points > s.resolution);
  BOOST_TEST(s.monotone_points < s.resolution * s.resolution);
}

BOOST_AUTO_TEST_CASE(files_are_written) {
  const auto s = sweep(problem(0.5, laws::ImpactLawKind::Poisson), 6);
  const auto dir =
      std::filesystem::temp_directory_path() / ("impactkit_sweep_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  pc::writeSweepFiles(dir, s, "test");
  BOOST_TEST(std::filesystem::file_size(dir / "sweep.png") > 0u);
  BOOST_TEST(std::filesystem::file_size(dir / "sweep.svg") > 0u);
  BOOST_TEST(pc::sweepCsv(s).size() > 0u);
  BOOST_TEST(!std::filesystem::exists(dir / "sweep.png.tmp"));
  std::filesystem::remove_all(dir);
}

BOOST_AUTO_TEST_CASE(needs_two_contacts) {
  const pc::CertificationProblem one(
      MatrixXd::Identity(1, 1), MatrixXd::Identity(1, 1),
      laws::ImpactLaw{laws::ImpactLawKind::Newton, VectorXd::Constant(1, 0.5)},
      pc::CertificationDomain::Switched, {laws::ContactSet::all(1)});
  BOOST_CHECK_THROW((void)pc::sweepRestitution(one), std::invalid_argument);
}

// The stop flag (a front end's Ctrl-C) is polled before every column: set by the progress
// callback after column 3 of 11, the sweep throws StudyInterrupted before a 4th column.
BOOST_AUTO_TEST_CASE(a_stop_flag_ends_the_sweep_before_the_next_column) {
  std::atomic<bool> stop{false};
  std::size_t columns = 0;
  pc::SweepOptions o;
  o.resolution = 11;
  o.stop = &stop;
  o.on_progress = [&](std::size_t done, std::size_t) {
    columns = done;
    if (done == 3) stop = true;
  };
  BOOST_CHECK_THROW((void)pc::sweepRestitution(problem(0.8, laws::ImpactLawKind::Newton), o),
                    pc::StudyInterrupted);
  BOOST_TEST(columns == 3u);
}
