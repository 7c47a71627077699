#include "impactkit/proofs_checks/region_interior.hpp"

#include <glpk.h>

#include <algorithm>
#include <stdexcept>
#include <string>
#include <vector>

namespace impactkit::proofs_checks {

struct RegionInteriorSolver::Impl {
  glp_prob* lp = nullptr;
  glp_smcp parm{};
  std::vector<int> ind;
  std::vector<double> val;
  Impl() {
    lp = glp_create_prob();
    glp_init_smcp(&parm);
    parm.msg_lev = GLP_MSG_OFF;  // GLPK prints nothing; failures are reported by exception
    parm.presolve = GLP_OFF;
  }
  ~Impl() { glp_delete_prob(lp); }
  Impl(const Impl&) = delete;
  Impl& operator=(const Impl&) = delete;
};

RegionInteriorSolver::RegionInteriorSolver(RegionInteriorOptions options)
    : impl_(std::make_unique<Impl>()), options_(options) {}
RegionInteriorSolver::~RegionInteriorSolver() = default;
RegionInteriorSolver::RegionInteriorSolver(RegionInteriorSolver&&) noexcept = default;
RegionInteriorSolver& RegionInteriorSolver::operator=(RegionInteriorSolver&&) noexcept = default;

RegionInterior RegionInteriorSolver::solve(const Eigen::Ref<const Eigen::MatrixXd>& rows) {
  const int m = static_cast<int>(rows.cols());
  double largest = 0.0;
  for (Eigen::Index r = 0; r < rows.rows(); ++r) largest = std::max(largest, rows.row(r).norm());
  std::vector<Eigen::Index> kept;
  for (Eigen::Index r = 0; r < rows.rows(); ++r) {
    if (rows.row(r).norm() > options_.zero_row_tolerance * largest) kept.push_back(r);
  }
  RegionInterior out;
  out.rows_used = static_cast<int>(kept.size());
  glp_prob* lp = impl_->lp;
  glp_erase_prob(lp);
  glp_set_obj_dir(lp, GLP_MAX);
  // Columns 1..m: x in [-1, 1]; column m+1: t <= 1.
  glp_add_cols(lp, m + 1);
  for (int j = 1; j <= m; ++j) glp_set_col_bnds(lp, j, GLP_DB, -1.0, 1.0);
  glp_set_col_bnds(lp, m + 1, GLP_UP, 0.0, 1.0);
  glp_set_obj_coef(lp, m + 1, 1.0);
  if (!kept.empty()) glp_add_rows(lp, static_cast<int>(kept.size()));
  auto& ind = impl_->ind;
  auto& val = impl_->val;
  ind.assign(static_cast<std::size_t>(m) + 2, 0);
  val.assign(static_cast<std::size_t>(m) + 2, 0.0);
  for (std::size_t k = 0; k < kept.size(); ++k) {
    const int i = static_cast<int>(k) + 1;
    const double norm = rows.row(kept[k]).norm();
    for (int j = 0; j < m; ++j) {
      ind[static_cast<std::size_t>(j) + 1] = j + 1;
      val[static_cast<std::size_t>(j) + 1] = rows(kept[k], j) / norm;
    }
    ind[static_cast<std::size_t>(m) + 1] = m + 1;
    val[static_cast<std::size_t>(m) + 1] = -1.0;  // a^T x - t >= 0
    glp_set_mat_row(lp, i, m + 1, ind.data(), val.data());
    glp_set_row_bnds(lp, i, GLP_LO, 0.0, 0.0);
  }
  const int rc = glp_simplex(lp, &impl_->parm);
  if (rc != 0) {
    throw std::runtime_error("region interior LP: GLPK simplex failed with code " +
                             std::to_string(rc));
  }
  const int status = glp_get_status(lp);
  if (status != GLP_OPT) {
    // x = 0, t = 0 is always feasible and t <= 1 bounds it: anything but optimal is a failure.
    throw std::runtime_error("region interior LP: GLPK status " + std::to_string(status) +
                             " (expected optimal)");
  }
  out.depth = glp_get_obj_val(lp);
  out.point.resize(m);
  for (int j = 0; j < m; ++j) out.point(j) = glp_get_col_prim(lp, j + 1);
  out.full_dimensional = out.depth > options_.full_dimension_tolerance;
  return out;
}

}  // namespace impactkit::proofs_checks
