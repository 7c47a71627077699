#include "impactkit/proofs_checks/restitution_sweep.hpp"

#include <fmt/format.h>

#include <cstdlib>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "impactkit/analysis/atomic_file.hpp"

namespace impactkit::proofs_checks {
namespace {

// Single-quoted for /bin/sh.
std::string shellQuote(const std::string& s) {
  std::string out = "'";
  for (char c : s) {
    if (c == '\'') {
      out += "'\\''";
    } else {
      out += c;
    }
  }
  return out + "'";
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
  analysis::writeFileAtomically(dir / "sweep.gp", script);
  const std::string cmd =
      "cd " + shellQuote(fs::absolute(dir).string()) + " && gnuplot sweep.gp > gnuplot.log 2>&1";
  const int rc = std::system(cmd.c_str());
  std::string log;
  {
    std::ifstream in(dir / "gnuplot.log");
    std::ostringstream s;
    s << in.rdbuf();
    log = s.str();
  }
  if (rc != 0 || !fs::exists(dir / "sweep.png.tmp") || !fs::exists(dir / "sweep.svg.tmp")) {
    throw std::runtime_error("sweep: gnuplot failed (exit " + std::to_string(rc) + ") rendering " +
                             (dir / "sweep.gp").string() + ": " + log);
  }
  fs::rename(dir / "sweep.png.tmp", dir / "sweep.png");
  fs::rename(dir / "sweep.svg.tmp", dir / "sweep.svg");
  std::error_code ec;
  if (log.empty()) fs::remove(dir / "gnuplot.log", ec);
}

}  // namespace impactkit::proofs_checks
