#pragma once
/// \file
/// \brief Is a polyhedral cone {x : a_i^T x >= 0} full-dimensional, and where is a point deep
/// inside it? One small linear program (GLPK simplex) per cone.
///
/// With the rows normalised, a_i <- a_i / |a_i|, the LP
///     max t  s.t.  a_i^T x >= t (every row),  -1 <= x <= 1,  t <= 1
/// has optimum t* = the radius of the largest ball centred at x* inside the cone (the box only
/// fixes the cone's scale). The cone is full-dimensional iff t* > 0; we require
/// t* > full_dimension_tolerance so that round-off never promotes a lower-dimensional piece
/// (a boundary between two pieces) to a full-dimensional one. Rows that vanish to round-off
/// (|a_i| <= zero_row_tolerance * max_j |a_j|) state 0 >= 0 and are dropped: they occur when an
/// LCP is degenerate on the whole piece (e.g. Poisson with eps_i = 0, where the expansion sees
/// gamma^C_i = 0 identically).

#include <Eigen/Core>
#include <memory>

namespace impactkit::proofs_checks {

struct RegionInteriorOptions {
  /// A row counts as zero when its norm is below this times the largest row norm of the cone.
  double zero_row_tolerance = 1e-10;
  /// Full-dimensional iff the inscribed-ball radius t* (in the unit box) exceeds this.
  double full_dimension_tolerance = 1e-9;
};

struct RegionInterior {
  bool full_dimensional = false;
  double depth = 0.0;     ///< t*: every point within this distance of `point` lies in the cone
  Eigen::VectorXd point;  ///< x*, in [-1, 1]^m
  int rows_used = 0;      ///< rows left after dropping zero rows
};

/// Holds one GLPK problem object, reused between calls (no global state; one solver per
/// thread). Throws std::runtime_error naming the GLPK status if the simplex fails.
class RegionInteriorSolver {
 public:
  explicit RegionInteriorSolver(RegionInteriorOptions options = {});
  ~RegionInteriorSolver();
  RegionInteriorSolver(const RegionInteriorSolver&) = delete;
  RegionInteriorSolver& operator=(const RegionInteriorSolver&) = delete;
  RegionInteriorSolver(RegionInteriorSolver&&) noexcept;
  RegionInteriorSolver& operator=(RegionInteriorSolver&&) noexcept;

  /// The LP above for the cone with rows `rows` (r x m).
  [[nodiscard]] RegionInterior solve(const Eigen::Ref<const Eigen::MatrixXd>& rows);
  [[nodiscard]] const RegionInteriorOptions& options() const { return options_; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  RegionInteriorOptions options_;
};

}  // namespace impactkit::proofs_checks
