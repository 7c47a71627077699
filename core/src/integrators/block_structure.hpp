#pragma once
/// \file
/// \brief The coupling structure of a generator A (z' = A z) and the matrix functions that use it:
/// e^{A t} and the eigenvalues of A, one dense computation per block instead of one on all of A.
///
/// State i depends on state j when A(i, j) != 0. The strongly connected components ("blocks") of
/// that graph, in an order where a block depends only on itself and earlier ones, make A block
/// triangular; the closure of a block (every state it depends on, transitively, itself
/// included) is an invariant set: the rows of A on a closure have their nonzeros in its columns.
/// Hence, exactly,
///   - (e^{A t})(S, :) is zero outside the columns of closure(S), and there it is the S rows of
///     e^{A[cl, cl] t}, the exponential of the closed subsystem (one Pade scaling and squaring on
///     |cl| states; the augmented harmonic states sit in every forced block's closure, so a
///     resonance needs no special case, as for the whole A);
///   - the eigenvalues of A are the union of those of its diagonal blocks A[S, S].
/// The modal Galerkin beam in free flight has one 2 x 2 block per mode and per state (q_i, u_i),
/// closed with its forcing harmonic (4 states): O(f) work for what costs O(f^3) on all of A.
/// A coupled mode (stuck contacts) is one large block: the same work as on all of A, no more.

#include <Eigen/Core>
#include <vector>

namespace impactkit::core::detail {

struct BlockStructure {
  /// The blocks (strongly connected components), each a sorted list of state indices; a block
  /// depends only on itself and on blocks before it.
  std::vector<std::vector<int>> blocks;
  /// closure[b]: sorted indices of every state block b depends on, itself included.
  std::vector<std::vector<int>> closure;
};

[[nodiscard]] BlockStructure blockStructure(const Eigen::MatrixXd& A);

/// e^{A t}: for each block not yet covered, largest closure first, one Pade on A[cl, cl] t,
/// whose rows fill the rows of every block inside cl (their closures lie inside it).
[[nodiscard]] Eigen::MatrixXd blockExp(const Eigen::MatrixXd& A, double t, const BlockStructure& s);

/// The eigenvalues of A, block by block (Eigen's real Schur form of each A[S, S]); throws
/// std::runtime_error when one does not converge.
[[nodiscard]] Eigen::VectorXcd blockEigenvalues(const Eigen::MatrixXd& A, const BlockStructure& s);

}  // namespace impactkit::core::detail
