#include "impactkit/proofs_checks/restitution_sweep.hpp"

#include <fmt/format.h>

#include <sstream>
#include <stdexcept>

#include "impactkit/analysis/atomic_file.hpp"
#include "impactkit/analysis/gnuplot.hpp"
#include "impactkit/proofs_checks/study_interrupted.hpp"

namespace impactkit::proofs_checks {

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
    throwIfStopped(options.stop, "restitution sweep");
    for (int j = 0; j < options.resolution; ++j) {
      eps << sweep.eps(i), sweep.eps(j);
      const auto cert = certifyExactly(problem.withRestitution(eps), solver, exact);
      sweep.L_S(j, i) = cert.L_S;
      if (cert.monotone) ++sweep.monotone_points;
    }
    if (options.on_progress)
      options.on_progress(static_cast<std::size_t>(i) + 1,
                          static_cast<std::size_t>(options.resolution));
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
  const bool all_monotone = sweep.monotone_points == sweep.resolution * sweep.resolution;
  // White where the point is monotone (column 4: L_S <= 1 + tolerance, drawn at L_S = 1, the
  // bottom of the colour bar), shades of red above. gnuplot writes to temporary names that are
  // renamed afterwards so that a reader never sees a half-written picture.
  std::string script;
  script += "set encoding utf8\n";
  script += "set datafile separator ','\n";
  script += "set xlabel 'eps_1'\nset ylabel 'eps_2'\nset size square\n";
  script += "set xrange [-0.005:1.005]\nset yrange [-0.005:1.005]\n";
  if (all_monotone) {
    // No point above 1: a colour bar would only show rounding; say it in words instead.
    script += "set cbrange [0:1]\nunset colorbox\n";
    script += "set palette defined (0 'white', 1 'white')\n";
    script += fmt::format(
        "set label 1 'monotone at all {} grid points (L_S <= 1 + {:g})' at graph 0.5, graph 0.5 "
        "center front noenhanced\n",
        sweep.resolution * sweep.resolution, sweep.monotonicity_tolerance);
  } else {
    const double top = std::max(1.0 + 1e-6, sweep.L_S.maxCoeff());
    script += fmt::format(
        "set cbrange [1:{:.10g}]\nset cblabel 'L_S (white: monotone, L_S <= 1)' noenhanced\n", top);
    script += "set palette defined (0 'white', 0.001 '#fdd49e', 0.5 '#fc8d59', 1 '#b30000')\n";
  }
  // The title is user text (the system's name): a single-quoted literal, printed as it is.
  script += "set title " + analysis::gnuplotString(title) + " noenhanced\n";
  script += "set key off\n";
  const std::string plot =
      "plot 'sweep.csv' skip 1 using 1:2:(($4 == 1) ? 1 : $3) with image, x with lines lc "
      "'black' dt 2\n";
  script += "set terminal pngcairo size 800,700\nset output 'sweep.png.tmp'\n" + plot;
  script += "set terminal svg size 800,700\nset output 'sweep.svg.tmp'\n" + plot;
  script += "unset output\n";
  // runGnuplot writes sweep.gp and sends gnuplot's messages to sweep.log; its GnuplotError is
  // one line with gnuplot's first error line. The picture keeps its historical log name
  // gnuplot.log, and an empty log is noise.
  analysis::runGnuplot(dir, "sweep", script);
  if (!fs::exists(dir / "sweep.png.tmp") || !fs::exists(dir / "sweep.svg.tmp")) {
    throw analysis::GnuplotError("sweep: gnuplot wrote no sweep.png.tmp/sweep.svg.tmp rendering " +
                                 (dir / "sweep.gp").string() + "; see " +
                                 (dir / "sweep.log").string());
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
