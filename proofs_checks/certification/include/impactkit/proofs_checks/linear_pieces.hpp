#pragma once
/// \file
/// \brief The linear pieces of the constraint-velocity map S (eq. 19): S is continuous,
/// piecewise linear and positively homogeneous, and each piece is a polyhedral cone.
///
/// Every LCP of eqs. 12-14 has a unique solution (G SPD), fixed by its active set, so on the
/// set of gamma- that share the active sets the law is linear: gamma+ = S_P gamma-,
/// Lambda = K_P gamma-, S_P = I + G K_P (eq. 3 in constraint space).
///  - Newton on J (eq. 12), active set A (Lambda_A > 0):
///      Lambda_A = -G_AA^-1 (I + E)_A gamma-_A; region Lambda_A >= 0, xi_{J\A} >= 0 with
///      xi = gamma+ + E gamma-.
///  - Poisson on J (eqs. 13-14), compression active set C and expansion active set X:
///      Lambda^C = K_C gamma-, K_C = -[G_CC^-1 P_C] on rows C; gamma^C = T_C gamma-, T_C = I + G
///      K_C; before expansion B gamma- = gamma^C + G E Lambda^C, B = T_C + G E K_C; z_X = -G_XX^-1
///      (B gamma-)_X; gamma+ = B gamma- + G_{:,X} z_X; region Lambda^C_C >= 0, gamma^C_{J\C} >= 0,
///      z_X >= 0, gamma+_{J\X} >= 0.
/// The geometric domain adds -gamma-_i >= 0 for i in J. S_P is affine in the restitution vector
/// (for fixed active sets), which the robustness margin exploits.

#include <Eigen/Core>
#include <string>
#include <vector>

#include "impactkit/laws/contact_set.hpp"
#include "impactkit/laws/impact_law.hpp"
#include "impactkit/proofs_checks/certification_problem.hpp"

namespace impactkit::proofs_checks {

/// Which piece: the closed set J and the active sets (Newton: A = first, second empty;
/// Poisson: C = first, X = second).
struct PieceKey {
  laws::ContactSet closed;
  laws::ContactSet first;
  laws::ContactSet second;
  /// "J={0,1} A={0}" (Newton) or "J={0,1} C={0,1} X={1}" (Poisson).
  [[nodiscard]] std::string label(laws::ImpactLawKind kind) const;
};

/// One linear piece and the rows a_i of its region {x : a_i^T x >= 0}, domain rows included.
/// Rows built from impulses are scaled by G_ii so that every row is in velocity units.
struct LinearPiece {
  PieceKey key;
  Eigen::MatrixXd S;       ///< m x m, gamma+ = S gamma- on the piece
  Eigen::MatrixXd K;       ///< m x m, Lambda = K gamma- on the piece
  Eigen::MatrixXd region;  ///< r x m
};

/// All 2^|J| (Newton) or 4^|J| (Poisson) combinatorial keys of a closed set, without deciding
/// which are full-dimensional.
[[nodiscard]] std::vector<PieceKey> enumeratePieceKeys(laws::ImpactLawKind kind,
                                                       const laws::ContactSet& closed);

/// The keys of the Poisson compression phase alone (Newton: same as enumeratePieceKeys), with
/// `second` empty: used to prune expansion pieces of compression pieces that are not
/// full-dimensional.
[[nodiscard]] std::vector<laws::ContactSet> enumerateSubsets(const laws::ContactSet& closed);

/// Builds S_P, K_P and the region of a piece for the law's kind and restitution.
/// Throws std::invalid_argument if an active set is not a subset of the closed set.
[[nodiscard]] LinearPiece buildPiece(const Eigen::MatrixXd& G, const laws::ImpactLaw& law,
                                     CertificationDomain domain, const PieceKey& key);

/// The region rows of the Poisson compression phase only (Lambda^C_C >= 0, gamma^C_{J\C} >= 0,
/// plus the domain rows): a necessary condition for every piece (C, X).
[[nodiscard]] Eigen::MatrixXd compressionRegion(const Eigen::MatrixXd& G,
                                                CertificationDomain domain,
                                                const laws::ContactSet& closed,
                                                const laws::ContactSet& compression);

/// S_P(eps) = S0 + sum_i eps_i S_i for a fixed key (exact: S_P is affine in eps).
struct AffinePieceMap {
  Eigen::MatrixXd S0;
  std::vector<Eigen::MatrixXd> S_eps;  ///< one per contact
};
[[nodiscard]] AffinePieceMap affinePieceMap(const Eigen::MatrixXd& G, laws::ImpactLawKind kind,
                                            const PieceKey& key);

}  // namespace impactkit::proofs_checks
