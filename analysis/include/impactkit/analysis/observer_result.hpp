#pragma once
/// \file
/// \brief The observer's measure of synchronisation: the Lyapunov function
/// V = 1/2 |u_m - u_s|_M^2 + 1/2 |q_m - q_s|_K^2 (eq. 47) and its modal parts V_i (eq. 53),
/// collected from a run's samples: the trajectory (streamed to CSV), V at the report times,
/// the largest increase of V (Theorem 1: none, up to integration error) and the sync time.

#include <Eigen/Core>
#include <iosfwd>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "impactkit/core/engine/simulation_result.hpp"
#include "impactkit/core/model/linear_lagrangian_system.hpp"

namespace impactkit::analysis {

/// The undamped modes of (K, M): K phi_i = omega_i^2 M phi_i, Phi^T M Phi = I, omega ascending.
/// With modal coordinates eta = Phi^T M e of an error e, V = sum_i V_i with
/// V_i = 1/2 (Phi^T M v)_i^2 + 1/2 omega_i^2 eta_i^2; for the beam (M, K diagonal) V_i is eq. 53.
struct ModalBasis {
  Eigen::MatrixXd Phi;
  Eigen::VectorXd omega_squared;
  Eigen::MatrixXd PhiT_M;  ///< Phi^T M (f x f), applied to e and v
};
[[nodiscard]] ModalBasis modalBasis(const core::LinearLagrangianSystem& system);

/// V of eq. 47 for an error (e, v), and its modal parts (written into Vi, resized).
[[nodiscard]] double observerEnergy(const core::LinearLagrangianSystem& system,
                                    const Eigen::Ref<const Eigen::VectorXd>& e,
                                    const Eigen::Ref<const Eigen::VectorXd>& v);
void modalEnergies(const ModalBasis& basis, const Eigen::Ref<const Eigen::VectorXd>& e,
                   const Eigen::Ref<const Eigen::VectorXd>& v, Eigen::VectorXd& Vi);

/// The report times of summary.json ("V_at", "q_m_at", ...): 1, 2, 5, ..., 1000 s.
[[nodiscard]] const std::vector<double>& reportTimes();

/// The numbers a run's summary reports about V and the states (what is there depends on the
/// run: V only with master and slave).
struct ObserverSummary {
  bool has_master = false, has_slave = false, has_error = false;
  double V0 = 0.0, V_end = 0.0;
  std::map<double, double> V_at;
  std::map<double, Eigen::VectorXd> q_m_at, u_m_at, q_s_at, u_s_at;
  Eigen::VectorXd Vi_end;
  /// Largest increase V(t_k) - V(t_{k-1}) between consecutive samples (grid and both sides of
  /// every event), and the time t_k where it ends; 0 / NaN if V never increases.
  double max_V_increase = 0.0;
  double max_V_increase_t = 0.0;
  /// Same for the modal sum check: max_k |sum_i V_i - V| / max(V, tiny) over the samples.
  double max_modal_sum_error = 0.0;
  /// First t after which V <= sync_fraction * V0 holds until the end (none if V_end above).
  std::optional<double> sync_time;
  double sync_fraction = 1e-6;
  long samples = 0;
};

/// A run's samples in memory (the Python module's arrays): the columns of trajectory.csv in
/// its order, each sample's row appended to `values` (row-major, the same doubles as the CSV's
/// text; the kind column as 0 grid, 1 pre, 2 post: core::SampleKind's order).
struct RunTable {
  std::vector<std::string> columns;
  std::vector<double> values;
  [[nodiscard]] std::size_t rows() const {
    return columns.empty() ? 0 : values.size() / columns.size();
  }
};

/// Consumes a run's samples: computes V and V_i, writes one CSV line per sample, and collects
/// the summary. Columns: t, kind, q_m*, u_m*, q_s*, u_s*, g_m*, g_s* (gaps W^T q + g_r + r(t)
/// of master and slave), V, V_1..V_f, as far as the run has them.
class ObserverRecorder {
 public:
  /// `csv` may be null (no trajectory file). Lines are written whole (buffered by line).
  ObserverRecorder(const core::LinearLagrangianSystem& system, bool has_master, bool has_slave,
                   std::ostream* csv);
  ~ObserverRecorder();
  ObserverRecorder(const ObserverRecorder&) = delete;
  ObserverRecorder& operator=(const ObserverRecorder&) = delete;

  void operator()(const core::Sample& s);
  /// Also appends every sample's row to `table` (columns set here); null: none.
  void collect(RunTable* table);
  /// Flushes the CSV and returns the summary (call once, after the run).
  [[nodiscard]] ObserverSummary finish();
  /// Column names of the CSV, in order.
  [[nodiscard]] const std::vector<std::string>& columns() const { return columns_; }
  /// 1-based column index of a name (for gnuplot); throws std::out_of_range.
  [[nodiscard]] int column(const std::string& name) const;

 private:
  void flushBuffer();
  const core::LinearLagrangianSystem& sys_;
  bool has_master_, has_slave_;
  std::ostream* csv_;
  RunTable* table_ = nullptr;
  ModalBasis basis_;
  std::vector<std::string> columns_;
  std::string buffer_;
  ObserverSummary sum_;
  bool first_ = true;
  double V_prev_ = 0.0;
  bool any_above_ = false;
  double t_after_last_above_ = 0.0;
  bool need_next_ = false;
  std::size_t next_report_ = 0;
  Eigen::VectorXd Vi_, e_, v_, g_;
};

}  // namespace impactkit::analysis
