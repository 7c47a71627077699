#include "impactkit/proofs_checks/restitution_sweep.hpp"

#include <fmt/format.h>

#include <fstream>
#include <sstream>
#include <stdexcept>

#include "impactkit/analysis/atomic_file.hpp"
#include "impactkit/analysis/gnuplot.hpp"

namespace impactkit::proofs_checks {
namespace {

std::string fileText(const std::filesystem::path& path) {
  std::ifstream in(path);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

}  // namespace

RestitutionSweep sweepRestitution(const CertificationProblem& problem,
                                  const SweepOptions& options) {
  if (problem.contacts() != 2) {
    throw std::invalid_argument("sweep: needs exactly 2 contacts, the system has " +
                                std::to_string(problem.contacts()));
  }
  if (options.resolution < 2) throw std::invalid_argument("sweep resolution: must be >= 2");
  RestitutionSweep sweep;
  sweep.resolution = options.resolution;
  sweep.monotonicity_tolerance = options.exact.monotonicity_tolerance;
  sweep.L_S.resize(options.resolution, options.resolution);
  ExactCertificateOptions exact = options.exact;
  exact.compute_Z = false;
  exact.build_counterexample = false;
  RegionInteriorSolver solver(exact.region);
  Eigen::VectorXd eps(2);
  for (int i = 0; i < options.resolution; ++i) {
    for (int j = 0; j < options.resolution; ++j) {
      eps << sweep.eps(i), sweep.eps(j);
      const auto cert = certifyExactly(problem.withRestitution(eps), solver, exact);
      sweep.L_S(j, i) = cert.L_S;
      if (cert.monotone) ++sweep.monotone_points;
    }
  }
  return sweep;
}

std::string sweepCsv(const RestitutionSweep& sweep) {
  std::ostringstream out;
  out << "eps1,eps2,L_S,monotone\n";
  for (int i = 0; i < sweep.resolution; ++i) {
    for (int j = 0; j < sweep.resolution; ++j) {
      const double L = sweep.L_S(j, i);
      out << fmt::format("{:.6g},{:.6g},{:.17g},{}\n", sweep.eps(i), sweep.eps(j), L,
                         L <= 1.0 + sweep.monotonicity_tolerance ? 1 : 0);
    }
    out << '\n';
  }
  return out.str();
}

void writeSweepFiles(const std::filesystem::path& dir, const RestitutionSweep& sweep,
                     const std::string& title) {
  namespace fs = std::filesystem;
  analysis::writeFileAtomically(dir / "sweep.csv", sweepCsv(sweep));
  const double top = std::max(1.01, sweep.L_S.maxCoeff());
  // White where L_S <= 1 (monotone), shades of red above; gnuplot writes to temporary names
  // that are renamed afterwards so that a reader never sees a half-written picture.
  std::string script;
  script += "set datafile separator ','\n";
  script += "set xlabel 'eps_1'\nset ylabel 'eps_2'\nset size square\n";
  script += "set xrange [-0.005:1.005]\nset yrange [-0.005:1.005]\n";
  script +=
      fmt::format("set cbrange [1:{:.10g}]\nset cblabel 'L_S (white: monotone, L_S <= 1)'\n", top);
  script += "set palette defined (0 '#fff5eb', 0.001 '#fdd49e', 0.5 '#fc8d59', 1 '#b30000')\n";
  script += fmt::format("set title \"{}\" noenhanced\n", title);
  script += "set key off\n";
  const std::string plot =
      "plot 'sweep.csv' skip 1 using 1:2:(($3 < 1) ? 1 : $3) with image, x with lines lc 'black' "
      "dt 2\n";
  script += "set terminal pngcairo size 800,700\nset output 'sweep.png.tmp'\n" + plot;
  script += "set terminal svg size 800,700\nset output 'sweep.svg.tmp'\n" + plot;
  script += "unset output\n";
  // runGnuplot writes sweep.gp and sends gnuplot's messages to sweep.log; the picture keeps its
  // historical log name gnuplot.log, and an empty log is noise.
  // The header promises gnuplot's own message in the exception, not only the log's name.
  try {
    analysis::runGnuplot(dir, "sweep", script);
  } catch (const std::runtime_error& e) {
    throw std::runtime_error(std::string("sweep: ") + e.what() + ": " +
                             fileText(dir / "sweep.log"));
  }
  if (!fs::exists(dir / "sweep.png.tmp") || !fs::exists(dir / "sweep.svg.tmp")) {
    throw std::runtime_error("sweep: gnuplot wrote no sweep.png.tmp/sweep.svg.tmp rendering " +
                             (dir / "sweep.gp").string() + ": " + fileText(dir / "sweep.log"));
  }
  fs::rename(dir / "sweep.png.tmp", dir / "sweep.png");
  fs::rename(dir / "sweep.svg.tmp", dir / "sweep.svg");
  std::error_code ec;
  if (fs::file_size(dir / "sweep.log", ec) == 0 && !ec) {
    fs::remove(dir / "sweep.log", ec);
  } else if (!ec) {
    fs::rename(dir / "sweep.log", dir / "gnuplot.log");
  }
}

}  // namespace impactkit::proofs_checks
