#pragma once
/// \file
/// \brief The robustness margin of a certification (issue item 4): the smallest change of the
/// restitution vector (2-norm) that flips the verdict, found with Ipopt and verified by the
/// exact certificate.
///
/// For a fixed piece P the map S_P(eps) is affine in eps (linear_pieces.hpp), so with
/// N_P(eps) = L_G^-1 S_P(eps) L_G:
///  - monotone law, nearest non-monotone eps': per piece P, from several starts,
///        min 1/2 |eps' - eps|^2  s.t.  |y|^2 = 1,  |N_P(eps') y|^2 >= (1 + threshold)^2,
///        0 <= eps' <= 1,
///    a non-convex NLP (Ipopt finds local solutions only; pieces whose norm stays <= 1 on the
///    whole box, checked exactly at its vertices by convexity, are skipped); every candidate eps'
///    is kept only if the exact certificate at eps' says L_S > 1 (P must be full-dimensional there
///    too).
///  - non-monotone law, nearest monotone eps'': cutting planes. Each cut (P, y) is the convex
///    constraint |N_P(eps'') y|^2 <= 1; the convex QCQP  min 1/2 |eps'' - eps|^2 s.t. the cuts,
///    0 <= eps'' <= 1 is solved by Ipopt, the exact certificate is evaluated at eps'', and while
///    L_S(eps'') > 1 + tolerance the worst piece and its worst direction become a new cut.
/// Gradients, Jacobians and Lagrangian Hessians are exact (r = N_P(eps) y is bilinear in
/// (eps, y), so they are short closed forms); Ipopt's bound relaxation is switched off. Ipopt's
/// output is suppressed (print_level 0, sb yes). Either way the reported distance is an upper bound
/// on the true margin (Ipopt is local), and eps' is verified.

#include <Eigen/Core>
#include <atomic>
#include <cstdint>
#include <string>

#include "impactkit/proofs_checks/certification_problem.hpp"
#include "impactkit/proofs_checks/exact_certificate.hpp"

namespace impactkit::proofs_checks {

struct MarginOptions {
  int starts = 4;          ///< Ipopt starts per piece (monotone law)
  std::uint64_t seed = 1;  ///< for the random starts
  /// Non-monotone target: |N_P(eps') y| >= 1 + threshold (a strict violation, not a tie).
  double threshold = 1e-6;
  int max_rounds = 40;  ///< cutting-plane rounds (non-monotone law)
  double ipopt_tolerance = 1e-10;
  int ipopt_max_iterations = 200;
  ExactCertificateOptions exact;
  /// Polled before every Ipopt start and round (null: never): set, StudyInterrupted is thrown.
  const std::atomic<bool>* stop = nullptr;
};

struct RobustnessMargin {
  /// "to_non_monotone" (the law was monotone) or "to_monotone".
  std::string direction;
  bool found = false;               ///< a verified eps' exists
  double distance = 0.0;            ///< |eps' - eps|_2 (an upper bound on the true margin)
  Eigen::VectorXd restitution;      ///< eps'
  double L_S_at_restitution = 0.0;  ///< exact certificate at eps'
  std::string piece;                ///< the piece whose norm crosses 1
  int ipopt_solves = 0;
  /// Pieces skipped because ||N_P(e)|| <= 1 + threshold at every vertex of [0, 1]^m, hence (by
  /// convexity in e) on the whole box.
  int pieces_pruned = 0;
  int ipopt_infeasible = 0;  ///< solves Ipopt found locally infeasible (piece cannot cross 1)
  int ipopt_failures = 0;    ///< other unsuccessful solves (their points unused)
};

/// Throws std::runtime_error if Ipopt cannot be initialised.
[[nodiscard]] RobustnessMargin robustnessMargin(const CertificationProblem& problem,
                                                const MarginOptions& options = {});

}  // namespace impactkit::proofs_checks
