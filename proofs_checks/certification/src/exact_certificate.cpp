#include "impactkit/proofs_checks/exact_certificate.hpp"

#include <Eigen/SVD>
#include <algorithm>
#include <cmath>

namespace impactkit::proofs_checks {
namespace {

// |Z_P|_M = ||L_M^T Z_P L_M^-T||_2 = ||L_M^-1 Z_P^T L_M||_2 (a matrix and its transpose share
// singular values), Z_P = I + M^-1 W K_P W^T.
double normZ(const CertificationProblem& problem, const Eigen::MatrixXd& K) {
  const auto f = problem.dofs();
  const Eigen::MatrixXd Z =
      Eigen::MatrixXd::Identity(f, f) + problem.massInverseW() * K * problem.W().transpose();
  const Eigen::MatrixXd L = problem.massFactor().matrixL();
  const Eigen::MatrixXd N = problem.massFactor().matrixL().solve(Z.transpose() * L);
  return Eigen::JacobiSVD<Eigen::MatrixXd>(N).singularValues()(0);
}

void consider(const CertificationProblem& problem, const LinearPiece& piece,
              const RegionInterior& interior, const ExactCertificateOptions& options,
              ExactCertificate& cert) {
  CertifiedPiece c;
  c.key = piece.key;
  c.label = piece.key.label(problem.law().kind);
  c.S = piece.S;
  c.K = piece.K;
  c.norm_S = normGInverse(problem.delassusFactor(), piece.S, &c.worst_direction);
  if (options.compute_Z) c.norm_Z = normZ(problem, piece.K);
  c.interior_point = interior.point;
  c.depth = interior.depth;
  cert.pieces.push_back(std::move(c));
  const int idx = static_cast<int>(cert.pieces.size()) - 1;
  if (cert.worst_S < 0 || cert.pieces.back().norm_S > cert.L_S) {
    cert.worst_S = idx;
    cert.L_S = cert.pieces.back().norm_S;
  }
  if (options.compute_Z && (cert.worst_Z < 0 || cert.pieces.back().norm_Z > cert.L_Z)) {
    cert.worst_Z = idx;
    cert.L_Z = cert.pieces.back().norm_Z;
  }
}

}  // namespace

double normGInverse(const Eigen::LLT<Eigen::MatrixXd>& G_factor, const Eigen::MatrixXd& S,
                    Eigen::VectorXd* direction) {
  const Eigen::MatrixXd L = G_factor.matrixL();
  const Eigen::MatrixXd N = G_factor.matrixL().solve(S * L);
  if (direction == nullptr) return Eigen::JacobiSVD<Eigen::MatrixXd>(N).singularValues()(0);
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(N, Eigen::ComputeFullV);
  // N attains its norm at the right singular vector v; in gamma coordinates d = L v.
  *direction = L * svd.matrixV().col(0);
  direction->normalize();
  return svd.singularValues()(0);
}

ExactCertificate certifyExactly(const CertificationProblem& problem, RegionInteriorSolver& solver,
                                const ExactCertificateOptions& options) {
  ExactCertificate cert;
  const auto& G = problem.G();
  const auto& law = problem.law();
  for (const auto& J : problem.closedSets()) {
    if (law.kind == laws::ImpactLawKind::Newton) {
      for (const auto& key : enumeratePieceKeys(law.kind, J)) {
        ++cert.pieces_enumerated;
        const LinearPiece piece = buildPiece(G, law, problem.domain(), key);
        const RegionInterior interior = solver.solve(piece.region);
        if (interior.full_dimensional) consider(problem, piece, interior, options, cert);
      }
    } else {
      const auto subsets = enumerateSubsets(J);
      for (const auto& C : subsets) {
        // A compression piece that is not full-dimensional has no full-dimensional expansion
        // piece: prune its 2^|J| expansion keys with one LP.
        ++cert.pieces_enumerated;
        if (!solver.solve(compressionRegion(G, problem.domain(), J, C)).full_dimensional) continue;
        for (const auto& X : subsets) {
          ++cert.pieces_enumerated;
          const LinearPiece piece = buildPiece(G, law, problem.domain(), {J, C, X});
          const RegionInterior interior = solver.solve(piece.region);
          if (interior.full_dimensional) consider(problem, piece, interior, options, cert);
        }
      }
    }
  }
  if (cert.worst_S < 0) {
    throw std::runtime_error(
        "exact certificate: no full-dimensional piece found (the pieces "
        "must cover the domain; check region tolerances)");
  }
  cert.monotone = cert.L_S <= 1.0 + options.monotonicity_tolerance;
  if (options.compute_Z) {
    cert.L_Z_predicted = problem.dofs() > problem.contacts() ? std::max(1.0, cert.L_S) : cert.L_S;
    cert.proposition1_holds = std::abs(cert.L_Z - cert.L_Z_predicted) <=
                              options.proposition_tolerance * std::max(1.0, cert.L_Z_predicted);
  }
  if (!cert.monotone && options.build_counterexample) {
    // A pair inside the worst piece along its worst direction: the ball of radius `depth`
    // around the interior point lies in the piece, so both points do.
    const auto& w = cert.pieces[static_cast<std::size_t>(cert.worst_S)];
    const Eigen::VectorXd g1 = w.interior_point;
    const Eigen::VectorXd g2 = w.interior_point + 0.5 * w.depth * w.worst_direction;
    cert.counterexample = evaluatePair(problem, w.key.closed, g1, g2);
  }
  return cert;
}

ExactCertificate certifyExactly(const CertificationProblem& problem,
                                const ExactCertificateOptions& options) {
  RegionInteriorSolver solver(options.region);
  return certifyExactly(problem, solver, options);
}

}  // namespace impactkit::proofs_checks
