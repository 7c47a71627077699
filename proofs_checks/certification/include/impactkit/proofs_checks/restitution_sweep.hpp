#pragma once
/// \file
/// \brief The monotone region in the (eps1, eps2) square for two contacts, by the exact
/// certificate on a grid, and its heat map (CSV, and PNG + SVG rendered by gnuplot).
///
/// It shows the paper's remark after Definition 3: equal coefficients (the diagonal) are
/// monotone, and so are different ones that are close or small; strong coupling shrinks the
/// region around the diagonal.

#include <Eigen/Core>
#include <atomic>
#include <filesystem>
#include <functional>
#include <string>

#include "impactkit/proofs_checks/certification_problem.hpp"
#include "impactkit/proofs_checks/exact_certificate.hpp"

namespace impactkit::proofs_checks {

struct SweepOptions {
  int resolution = 101;  ///< grid points per axis, eps_i = k / (resolution - 1)
  ExactCertificateOptions exact;
  /// Progress: (eps1 columns done, resolution), after every column, from the calling thread;
  /// the library draws nothing (cli/progress.hpp does).
  std::function<void(std::size_t done, std::size_t total)> on_progress;
  /// Polled before every column (null: never): set, StudyInterrupted is thrown.
  const std::atomic<bool>* stop = nullptr;
};

struct RestitutionSweep {
  int resolution = 0;
  Eigen::MatrixXd L_S;  ///< L_S(row = eps2 index, col = eps1 index)
  double monotonicity_tolerance = 0.0;
  int monotone_points = 0;
  [[nodiscard]] double eps(int k) const { return static_cast<double>(k) / (resolution - 1); }
};

/// Requires m = 2 (std::invalid_argument otherwise) and resolution >= 2; the problem's law kind,
/// domain and closed sets are kept, its restitution vector is replaced by each grid point.
[[nodiscard]] RestitutionSweep sweepRestitution(const CertificationProblem& problem,
                                                const SweepOptions& options = {});

/// "eps1,eps2,L_S,monotone" then one line per grid point, blank line between eps1 blocks
/// (gnuplot's grid format).
[[nodiscard]] std::string sweepCsv(const RestitutionSweep& sweep);

/// Writes DIR/sweep.csv and DIR/sweep.gp atomically, runs gnuplot on the script, and moves its
/// sweep.png and sweep.svg into place (white: monotone; an all-monotone sweep says so in words
/// instead of a colour bar). `title` is any text (quoted for gnuplot, printed as it is). Throws
/// analysis::GnuplotError (one line, with gnuplot's first error line) if it fails or produces no
/// file.
void writeSweepFiles(const std::filesystem::path& dir, const RestitutionSweep& sweep,
                     const std::string& title);

}  // namespace impactkit::proofs_checks
