#include "impactkit/analysis/observer_result.hpp"

#include "impactkit/core/io/io_error.hpp"

#include <fmt/format.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <iterator>
#include <limits>
#include <ostream>
#include <stdexcept>
#include <type_traits>

namespace impactkit::analysis {

ModalBasis modalBasis(const core::LinearLagrangianSystem& system) {
  // K phi = w^2 M phi; Eigen returns M-orthonormal eigenvectors (Phi^T M Phi = I), ascending.
  Eigen::GeneralizedSelfAdjointEigenSolver<Eigen::MatrixXd> es(system.K(), system.M());
  if (es.info() != Eigen::Success) {
    throw std::runtime_error("modal basis: generalized eigenproblem (K, M) failed");
  }
  ModalBasis b;
  b.Phi = es.eigenvectors();
  // Fix each mode's sign (largest component positive) so that modal outputs are reproducible.
  for (Eigen::Index i = 0; i < b.Phi.cols(); ++i) {
    Eigen::Index k = 0;
    b.Phi.col(i).cwiseAbs().maxCoeff(&k);
    if (b.Phi(k, i) < 0.0) b.Phi.col(i) *= -1.0;
  }
  b.omega_squared = es.eigenvalues();
  b.PhiT_M = b.Phi.transpose() * system.M();
  return b;
}

double observerEnergy(const core::LinearLagrangianSystem& system,
                      const Eigen::Ref<const Eigen::VectorXd>& e,
                      const Eigen::Ref<const Eigen::VectorXd>& v) {
  return system.incrementalEnergy(e, v);
}

void modalEnergies(const ModalBasis& basis, const Eigen::Ref<const Eigen::VectorXd>& e,
                   const Eigen::Ref<const Eigen::VectorXd>& v, Eigen::VectorXd& Vi) {
  const Eigen::VectorXd eta = basis.PhiT_M * e;
  const Eigen::VectorXd deta = basis.PhiT_M * v;
  Vi = 0.5 * (deta.array().square() + basis.omega_squared.array() * eta.array().square()).matrix();
}

const std::vector<double>& reportTimes() {
  static const std::vector<double> times{1, 2, 5, 10, 20, 50, 100, 200, 500, 1000};
  return times;
}

ObserverRecorder::ObserverRecorder(const core::LinearLagrangianSystem& system, bool has_master,
                                   bool has_slave, std::ostream* csv)
    : sys_(system),
      has_master_(has_master),
      has_slave_(has_slave),
      csv_(csv),
      basis_(modalBasis(system)) {
  sum_.has_master = has_master;
  sum_.has_slave = has_slave;
  sum_.has_error = has_master && has_slave;
  const int f = system.dofs();
  const int m = system.contacts();
  columns_ = {"t", "kind"};
  auto add = [&](const std::string& stem, int n) {
    for (int i = 1; i <= n; ++i) columns_.push_back(stem + std::to_string(i));
  };
  if (has_master) {
    add("q_m", f);
    add("u_m", f);
  }
  if (has_slave) {
    add("q_s", f);
    add("u_s", f);
  }
  if (has_master) add("g_m", m);
  if (has_slave) add("g_s", m);
  if (sum_.has_error) {
    columns_.push_back("V");
    add("V_", f);
  }
  if (csv_ != nullptr) {
    for (std::size_t i = 0; i < columns_.size(); ++i) buffer_ += (i ? "," : "") + columns_[i];
    buffer_ += '\n';
  }
}

ObserverRecorder::~ObserverRecorder() {
  // A run that failed midway leaves the lines sampled so far (whole lines only).
  try {
    flushBuffer();
  } catch (...) {  // NOLINT(bugprone-empty-catch): a destructor must not throw
  }
}

int ObserverRecorder::column(const std::string& name) const {
  const auto it = std::find(columns_.begin(), columns_.end(), name);
  if (it == columns_.end()) throw std::out_of_range("trajectory column '" + name + "' not present");
  return static_cast<int>(it - columns_.begin()) + 1;
}

void ObserverRecorder::flushBuffer() {
  if (csv_ == nullptr || buffer_.empty()) return;
  csv_->write(buffer_.data(), static_cast<std::streamsize>(buffer_.size()));
  csv_->flush();
  if (!*csv_) throw core::IoError("trajectory.csv: write failed");
  buffer_.clear();
}

void ObserverRecorder::operator()(const core::Sample& s) {
  double V = 0.0;
  if (sum_.has_error) {
    V = observerEnergy(sys_, s.e, s.v);
    modalEnergies(basis_, s.e, s.v, Vi_);
    // A finite error state whose V (eq. 47) overflows: every later comparison with V0 and the
    // summary would be meaningless (and NaN in the JSON). A numerical failure of the run at
    // this time, thrown before the sample touches the summary so that it keeps the last good V.
    if (!std::isfinite(V) || !Vi_.allFinite()) {
      throw core::SimulationError(fmt::format(
          "V overflows (V = {}) at t = {:.17g}: |e|_inf = {:.3g}, |v|_inf = {:.3g} (the error "
          "state is too large for double precision)",
          V, s.t, s.e.lpNorm<Eigen::Infinity>(), s.v.lpNorm<Eigen::Infinity>()));
    }
  }
  ++sum_.samples;
  if (sum_.has_error) {
    const double err = std::abs(Vi_.sum() - V) / std::max(V, std::numeric_limits<double>::min());
    if (V > 0.0) sum_.max_modal_sum_error = std::max(sum_.max_modal_sum_error, err);
    if (first_) {
      sum_.V0 = V;
    } else if (V - V_prev_ > sum_.max_V_increase) {
      sum_.max_V_increase = V - V_prev_;
      sum_.max_V_increase_t = s.t;
    }
    V_prev_ = V;
    sum_.V_end = V;
    sum_.Vi_end = Vi_;
    // Sync time: the sample after the last one above the threshold.
    if (V > sum_.sync_fraction * sum_.V0) {
      any_above_ = true;
      need_next_ = true;
    } else if (need_next_) {
      t_after_last_above_ = s.t;
      need_next_ = false;
    }
  }
  first_ = false;
  // Report times: the first grid sample at or after each report time.
  const auto& rt = reportTimes();
  if (s.kind == core::SampleKind::Grid) {
    while (next_report_ < rt.size() && s.t >= rt[next_report_] - 1e-9 * rt[next_report_]) {
      const double key = rt[next_report_];
      if (std::abs(s.t - key) <= 1e-9 * key) {
        if (sum_.has_error) sum_.V_at[key] = V;
        if (has_master_) {
          sum_.q_m_at[key] = s.q_m;
          sum_.u_m_at[key] = s.u_m;
        }
        if (has_slave_) {
          sum_.q_s_at[key] = s.q_s;
          sum_.u_s_at[key] = s.u_s;
        }
      }
      ++next_report_;
    }
  }
  // The values after t and kind, in the columns' order: put(vector) and put(V), for the CSV
  // line and the in-memory table alike.
  auto visit = [&](auto&& put) {
    if (has_master_) {
      put(s.q_m);
      put(s.u_m);
    }
    if (has_slave_) {
      put(s.q_s);
      put(s.u_s);
    }
    if (has_master_) put(sys_.gap(s.q_m, s.t));
    if (has_slave_) put(sys_.gap(s.q_s, s.t));
    if (sum_.has_error) {
      put(V);
      put(Vi_);
    }
  };
  if (table_ != nullptr) {
    auto& row = table_->values;
    row.push_back(s.t);
    row.push_back(static_cast<double>(static_cast<int>(s.kind)));
    visit([&](const auto& x) {
      if constexpr (std::is_same_v<std::decay_t<decltype(x)>, double>) {
        row.push_back(x);
      } else {
        row.insert(row.end(), x.data(), x.data() + x.size());
      }
    });
  }
  if (csv_ == nullptr) return;
  std::string& line = buffer_;
  // Formatted straight into the line buffer: no temporary string per number.
  auto out = std::back_inserter(line);
  fmt::format_to(out, "{},{}", s.t,
                 s.kind == core::SampleKind::Grid          ? "grid"
                 : s.kind == core::SampleKind::BeforeEvent ? "pre"
                                                           : "post");
  visit([&](const auto& x) {
    if constexpr (std::is_same_v<std::decay_t<decltype(x)>, double>) {
      fmt::format_to(out, ",{}", x);
    } else {
      for (Eigen::Index i = 0; i < x.size(); ++i) fmt::format_to(out, ",{}", x(i));
    }
  });
  line += '\n';
  if (buffer_.size() > (1u << 16)) flushBuffer();
}

void ObserverRecorder::collect(RunTable* table) {
  table_ = table;
  if (table_ != nullptr) table_->columns = columns_;
}

ObserverSummary ObserverRecorder::finish() {
  flushBuffer();
  if (sum_.has_error) {
    const bool synced_at_end = sum_.V_end <= sum_.sync_fraction * sum_.V0;
    if (synced_at_end) sum_.sync_time = any_above_ ? t_after_last_above_ : 0.0;
  }
  return sum_;
}

}  // namespace impactkit::analysis
