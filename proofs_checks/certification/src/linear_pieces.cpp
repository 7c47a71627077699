#include "impactkit/proofs_checks/linear_pieces.hpp"

#include <Eigen/Cholesky>
#include <stdexcept>

namespace impactkit::proofs_checks {
namespace {

bool isSubset(const laws::ContactSet& a, const laws::ContactSet& b) {
  for (int i : a) {
    if (!b.contains(i)) return false;
  }
  return true;
}

// The rows on A of -G_AA^-1 D, embedded in an m x m matrix (zero rows off A). D is |A| x m.
Eigen::MatrixXd embeddedSolve(const Eigen::MatrixXd& G, const laws::ContactSet& A,
                              const Eigen::MatrixXd& D) {
  const auto m = G.rows();
  Eigen::MatrixXd out = Eigen::MatrixXd::Zero(m, m);
  if (A.empty()) return out;
  const int k = A.size();
  Eigen::MatrixXd G_AA(k, k);
  for (int a = 0; a < k; ++a) {
    for (int b = 0; b < k; ++b) G_AA(a, b) = G(A[a], A[b]);
  }
  const Eigen::LLT<Eigen::MatrixXd> llt(G_AA);
  if (llt.info() != Eigen::Success) {
    throw std::invalid_argument("Delassus block G_AA for " + A.toString() +
                                " is not positive definite");
  }
  const Eigen::MatrixXd Y = -llt.solve(D);
  for (int a = 0; a < k; ++a) out.row(A[a]) = Y.row(a);
  return out;
}

// Rows of X on the set A, stacked.
Eigen::MatrixXd rowsOf(const Eigen::MatrixXd& X, const std::vector<int>& idx) {
  Eigen::MatrixXd out(static_cast<Eigen::Index>(idx.size()), X.cols());
  for (std::size_t a = 0; a < idx.size(); ++a)
    out.row(static_cast<Eigen::Index>(a)) = X.row(idx[a]);
  return out;
}

std::vector<int> minus(const laws::ContactSet& J, const laws::ContactSet& A) {
  std::vector<int> out;
  for (int j : J) {
    if (!A.contains(j)) out.push_back(j);
  }
  return out;
}

// Appends rows to a growing row list.
void append(std::vector<Eigen::RowVectorXd>& rows, const Eigen::MatrixXd& block) {
  for (Eigen::Index r = 0; r < block.rows(); ++r) rows.emplace_back(block.row(r));
}

void appendImpulseRows(std::vector<Eigen::RowVectorXd>& rows, const Eigen::MatrixXd& G,
                       const Eigen::MatrixXd& K, const laws::ContactSet& A) {
  // Scaled by G_ii: G_ii Lambda_i is the velocity change contact i alone would see.
  for (int i : A) rows.emplace_back(G(i, i) * K.row(i));
}

void appendDomainRows(std::vector<Eigen::RowVectorXd>& rows, CertificationDomain domain,
                      const laws::ContactSet& J, Eigen::Index m) {
  if (domain != CertificationDomain::Geometric) return;
  for (int j : J) {
    Eigen::RowVectorXd r = Eigen::RowVectorXd::Zero(m);
    r(j) = -1.0;  // gamma-_j <= 0
    rows.push_back(r);
  }
}

Eigen::MatrixXd stack(const std::vector<Eigen::RowVectorXd>& rows, Eigen::Index m) {
  Eigen::MatrixXd out(static_cast<Eigen::Index>(rows.size()), m);
  for (std::size_t r = 0; r < rows.size(); ++r) out.row(static_cast<Eigen::Index>(r)) = rows[r];
  return out;
}

// Lambda^C = K_C gamma-: rows C of -G_CC^-1 P_C.
Eigen::MatrixXd compressionImpulse(const Eigen::MatrixXd& G, const laws::ContactSet& C) {
  const auto m = G.rows();
  Eigen::MatrixXd P = Eigen::MatrixXd::Zero(C.size(), m);
  for (int a = 0; a < C.size(); ++a) P(a, C[a]) = 1.0;
  return embeddedSolve(G, C, P);
}

}  // namespace

std::string PieceKey::label(laws::ImpactLawKind kind) const {
  if (kind == laws::ImpactLawKind::Newton) {
    return "J=" + closed.toString() + " A=" + first.toString();
  }
  return "J=" + closed.toString() + " C=" + first.toString() + " X=" + second.toString();
}

std::vector<laws::ContactSet> enumerateSubsets(const laws::ContactSet& closed) {
  const int k = closed.size();
  std::vector<laws::ContactSet> out;
  for (unsigned mask = 0; mask < (1u << k); ++mask) {
    std::vector<int> idx;
    for (int a = 0; a < k; ++a) {
      if (mask & (1u << a)) idx.push_back(closed[a]);
    }
    out.emplace_back(std::move(idx));
  }
  return out;
}

std::vector<PieceKey> enumeratePieceKeys(laws::ImpactLawKind kind, const laws::ContactSet& closed) {
  const auto subsets = enumerateSubsets(closed);
  std::vector<PieceKey> keys;
  for (const auto& A : subsets) {
    if (kind == laws::ImpactLawKind::Newton) {
      keys.push_back({closed, A, {}});
    } else {
      for (const auto& X : subsets) keys.push_back({closed, A, X});
    }
  }
  return keys;
}

Eigen::MatrixXd compressionRegion(const Eigen::MatrixXd& G, CertificationDomain domain,
                                  const laws::ContactSet& closed,
                                  const laws::ContactSet& compression) {
  const auto m = G.rows();
  const Eigen::MatrixXd K_C = compressionImpulse(G, compression);
  const Eigen::MatrixXd T_C = Eigen::MatrixXd::Identity(m, m) + G * K_C;
  std::vector<Eigen::RowVectorXd> rows;
  appendImpulseRows(rows, G, K_C, compression);
  append(rows, rowsOf(T_C, minus(closed, compression)));
  appendDomainRows(rows, domain, closed, m);
  return stack(rows, m);
}

LinearPiece buildPiece(const Eigen::MatrixXd& G, const laws::ImpactLaw& law,
                       CertificationDomain domain, const PieceKey& key) {
  const auto m = G.rows();
  const auto& J = key.closed;
  if (!isSubset(key.first, J) || !isSubset(key.second, J)) {
    throw std::invalid_argument("piece " + key.label(law.kind) +
                                ": active sets must be subsets of the closed set");
  }
  if (law.restitution.size() != m) {
    throw std::invalid_argument("piece: restitution has " + std::to_string(law.restitution.size()) +
                                " entries for " + std::to_string(m) + " contacts");
  }
  const Eigen::VectorXd& eps = law.restitution;
  const Eigen::MatrixXd I = Eigen::MatrixXd::Identity(m, m);
  LinearPiece piece;
  piece.key = key;
  std::vector<Eigen::RowVectorXd> rows;
  if (law.kind == laws::ImpactLawKind::Newton) {
    const auto& A = key.first;
    // (I + E)_A P_A: Lambda_A = -G_AA^-1 (I + E)_A gamma-_A (eq. 12 with xi_A = 0).
    Eigen::MatrixXd D = Eigen::MatrixXd::Zero(A.size(), m);
    for (int a = 0; a < A.size(); ++a) D(a, A[a]) = 1.0 + eps(A[a]);
    piece.K = embeddedSolve(G, A, D);
    piece.S = I + G * piece.K;
    appendImpulseRows(rows, G, piece.K, A);
    Eigen::MatrixXd xi = piece.S;  // xi = gamma+ + E gamma-
    for (int i = 0; i < m; ++i) xi(i, i) += eps(i);
    append(rows, rowsOf(xi, minus(J, A)));
  } else {
    const auto& C = key.first;
    const auto& X = key.second;
    const Eigen::MatrixXd K_C = compressionImpulse(G, C);
    const Eigen::MatrixXd T_C = I + G * K_C;
    const Eigen::MatrixXd EK_C = eps.asDiagonal() * K_C;  // E Lambda^C
    const Eigen::MatrixXd B = T_C + G * EK_C;
    // z_X = -G_XX^-1 (B gamma-)_X, embedded on rows X.
    const Eigen::MatrixXd Z_X = embeddedSolve(G, X, rowsOf(B, X.indices()));
    piece.K = K_C + EK_C + Z_X;
    piece.S = B + G * Z_X;
    appendImpulseRows(rows, G, K_C, C);
    append(rows, rowsOf(T_C, minus(J, C)));
    appendImpulseRows(rows, G, Z_X, X);
    append(rows, rowsOf(piece.S, minus(J, X)));
  }
  appendDomainRows(rows, domain, J, m);
  piece.region = stack(rows, m);
  return piece;
}

AffinePieceMap affinePieceMap(const Eigen::MatrixXd& G, laws::ImpactLawKind kind,
                              const PieceKey& key) {
  const auto m = G.rows();
  laws::ImpactLaw law{kind, Eigen::VectorXd::Zero(m)};
  AffinePieceMap map;
  map.S0 = buildPiece(G, law, CertificationDomain::Switched, key).S;
  for (Eigen::Index i = 0; i < m; ++i) {
    law.restitution.setZero();
    law.restitution(i) = 1.0;
    map.S_eps.push_back(buildPiece(G, law, CertificationDomain::Switched, key).S - map.S0);
  }
  return map;
}

}  // namespace impactkit::proofs_checks
