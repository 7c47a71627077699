#pragma once
/// \file
/// \brief The exact certificate of maximal monotonicity (Section 5, Proposition 1): the exact
/// Lipschitz constants L_S of S in the G^-1 norm (eq. 19) and L_Z of Z in the M norm (eq. 20).
///
/// S is continuous and piecewise linear with conic pieces (linear_pieces.hpp). On a convex
/// domain the Lipschitz constant of such a map is the largest operator norm among the pieces
/// whose regions are full-dimensional in the domain: a segment between two points crosses
/// finitely many pieces, and inside a full-dimensional piece every direction is available.
/// With G = L_G L_G^T,   |S_P|_{G^-1} = || L_G^-1 S_P L_G ||_2,
/// and with M = L_M L_M^T and Z_P = I + M^-1 W K_P W^T,   |Z_P|_M = || L_M^T Z_P L_M^-T ||_2.
/// By Proposition 1 (monotone iff non-expansive), H is maximal monotone iff L_S <= 1; the
/// identity |Z_P v|^2_M = |S_P W^T v|^2_{G^-1} + |v_ker|^2_M predicts L_Z = max(1, L_S) when
/// f > m (W^T has a kernel) and L_Z = L_S when f = m, which is checked every time.

#include <Eigen/Core>
#include <optional>
#include <vector>

#include "impactkit/proofs_checks/certification_problem.hpp"
#include "impactkit/proofs_checks/linear_pieces.hpp"
#include "impactkit/proofs_checks/monotonicity_pair.hpp"
#include "impactkit/proofs_checks/region_interior.hpp"

namespace impactkit::proofs_checks {

struct ExactCertificateOptions {
  RegionInteriorOptions region;
  /// Monotone iff L_S <= 1 + monotonicity_tolerance (round-off in the piece norms is ~1e-15).
  double monotonicity_tolerance = 1e-9;
  /// Proposition 1 holds iff |L_Z - predicted| <= proposition_tolerance * max(1, predicted).
  double proposition_tolerance = 1e-9;
  /// false: L_S only (the sweep); L_Z, the Proposition 1 check and the counterexample are skipped.
  bool compute_Z = true;
  /// false: no counterexample pair is built for a non-monotone law.
  bool build_counterexample = true;
};

/// A full-dimensional piece and its figures.
struct CertifiedPiece {
  PieceKey key;
  std::string label;
  Eigen::MatrixXd S;
  Eigen::MatrixXd K;
  double norm_S = 0.0;              ///< |S_P|_{G^-1}
  double norm_Z = 0.0;              ///< |Z_P|_M (0 when not computed)
  Eigen::VectorXd interior_point;   ///< a gamma- deep inside the piece (in [-1, 1]^m)
  double depth = 0.0;               ///< inscribed-ball radius around interior_point
  Eigen::VectorXd worst_direction;  ///< a gamma- direction attaining norm_S, Euclidean unit
};

struct ExactCertificate {
  double L_S = 0.0;
  double L_Z = 0.0;
  int worst_S = -1;  ///< index into pieces
  int worst_Z = -1;
  std::vector<CertifiedPiece> pieces;  ///< the full-dimensional pieces only
  int pieces_enumerated = 0;           ///< combinatorial keys examined (after pruning)
  bool monotone = false;               ///< L_S <= 1 + tolerance
  double L_Z_predicted = 0.0;          ///< max(1, L_S) if f > m, L_S if f = m
  bool proposition1_holds = false;
  /// For a non-monotone law: a pair inside the worst piece, recomputed by laws::applyImpactLaw.
  std::optional<MonotonicityPair> counterexample;
};

/// Certifies every closed set of the problem; the constants are maxima over all of them.
/// Throws std::runtime_error if an LP fails (never a silent verdict).
[[nodiscard]] ExactCertificate certifyExactly(const CertificationProblem& problem,
                                              RegionInteriorSolver& solver,
                                              const ExactCertificateOptions& options = {});
[[nodiscard]] ExactCertificate certifyExactly(const CertificationProblem& problem,
                                              const ExactCertificateOptions& options = {});

/// |S|_{G^-1} = ||L_G^-1 S L_G||_2, and (optionally) a unit direction attaining it.
[[nodiscard]] double normGInverse(const Eigen::LLT<Eigen::MatrixXd>& G_factor,
                                  const Eigen::MatrixXd& S, Eigen::VectorXd* direction = nullptr);

}  // namespace impactkit::proofs_checks
