#pragma once
/// \file
/// \brief Random test matrices shared by the test modules (tests/support is on every test's
/// include path). Entries are drawn row by row from `rng`, so a test keeps its random sequence
/// whichever module it is in.

#include <Eigen/Core>
#include <random>

namespace impactkit::test {

/// r x c matrix with entries uniform in [-1, 1], drawn row by row.
template <class Rng>
Eigen::MatrixXd randomMatrix(int r, int c, Rng& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Eigen::MatrixXd B(r, c);
  for (int i = 0; i < r; ++i) {
    for (int j = 0; j < c; ++j) B(i, j) = u(rng);
  }
  return B;
}

/// A = B B^T + shift I with B = randomMatrix(n, n): symmetric positive definite, off-diagonal
/// couplings of both signs, eigenvalues in [shift, n + shift] (a moderate condition number).
template <class Rng>
Eigen::MatrixXd randomSpd(int n, Rng& rng, double shift = 0.5) {
  const Eigen::MatrixXd B = randomMatrix(n, n, rng);
  return B * B.transpose() + shift * Eigen::MatrixXd::Identity(n, n);
}

}  // namespace impactkit::test
