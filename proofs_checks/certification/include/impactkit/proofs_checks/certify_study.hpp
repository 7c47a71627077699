#pragma once
/// \file
/// \brief The certify study (`impactkit certify`, Python's impactkit.certify): is the impact law
/// maximal monotone (Definition 3, Section 5, Proposition 1)? The request as a front end gives
/// it, checked and run in one function both front ends call: the exact certificate and the
/// sampled checks, the optional Ipopt margin and restitution sweep, report.md / report.json
/// (and sweep.*) in a directory the study owns.

#include <Eigen/Core>
#include <atomic>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "impactkit/laws/impact_law.hpp"
#include "impactkit/proofs_checks/certification.hpp"
#include "impactkit/proofs_checks/restitution_sweep.hpp"
#include "impactkit/proofs_checks/study_interrupted.hpp"

namespace impactkit::proofs_checks {

/// The largest sweep resolution: its square of exact certificates (docs/certification.md).
inline constexpr int kMaxSweepResolution = 501;
/// The verdict is L_S <= 1 + tol; beyond 1e-6 the tolerance exceeds the pieces' round-off by
/// nine orders of magnitude and flips verdicts (docs/certification.md).
inline constexpr double kMaxMonotonicityTolerance = 1e-6;
/// Pieces whose inscribed radius (unit box) is at most tol are lower-dimensional.
inline constexpr double kMaxFullDimensionTolerance = 1e-3;

/// What a front end asks for (the defaults are the CLI's). Field paths of the errors:
/// "impact_law.kind", "certification.<member>".
struct CertifyRequest {
  std::optional<std::string> law;              ///< "newton" | "poisson"; none: the system's
  std::optional<Eigen::VectorXd> restitution;  ///< none: the system's
  std::string domain = "switched";             ///< "switched" | "geometric"
  std::optional<std::vector<int>> closed;      ///< the closed set; none: all contacts
  bool all_subsets = false;                    ///< every nonempty closed set (excludes closed)
  int samples = 100000;                        ///< random pairs of the sampled checks
  std::uint64_t seed = 1;                      ///< of the pairs and the margin's starts
  bool margin = false;                         ///< the Ipopt robustness margin
  int margin_starts = 4;                       ///< Ipopt starts per piece
  bool sweep = false;                          ///< the (eps1, eps2) square (2 contacts)
  int sweep_resolution = 101;                  ///< in [2, kMaxSweepResolution]
  double monotonicity_tolerance = 1e-9;        ///< in [0, kMaxMonotonicityTolerance]
  double full_dimension_tolerance = 1e-9;      ///< in (0, kMaxFullDimensionTolerance]
  std::function<void(const std::string&)> on_phase;  ///< "certifying", "sweeping ..."
  std::function<void(std::size_t, std::size_t)> on_sweep_progress;  ///< columns of the sweep
  /// A front end's interrupt (null: none), polled before every sampled pair, margin start and
  /// sweep column, and before the report is written: set, StudyInterrupted is thrown and no
  /// report is written (the directory holds none of a certify run's files).
  const std::atomic<bool>* stop = nullptr;
};

/// The system the study certifies: its mass matrix, constraint directions, law and name.
struct CertifySystem {
  Eigen::MatrixXd M, W;
  laws::ImpactLaw law;
  std::string name;
};

/// What the study found (report.json holds all of it).
struct CertifyOutcome {
  laws::ImpactLaw law;  ///< the law certified (the system's with the request's overrides)
  Certification certification;
  std::optional<RestitutionSweep> sweep;  ///< with the request's sweep
  /// "monotone L_S=... L_Z=... agree=yes": the CLI's stdout line.
  std::string verdict_line;
};

/// Checks the request (laws::InputError naming the field), owns `dir` (removes every file a
/// certify run writes; core::IoError when it cannot), certifies (StudyInterrupted when
/// request.stop is set: nothing written), and writes report.json,
/// report.md and, with the sweep, its files and figure (analysis::GnuplotError if gnuplot fails,
/// after every data file is written).
CertifyOutcome runCertifyStudy(const CertifySystem& system, const CertifyRequest& request,
                               const std::filesystem::path& dir);

}  // namespace impactkit::proofs_checks
