#pragma once
/// \file
/// \brief ExactIntegrator: the smooth phases of the event-driven engine integrated in closed form.
///
/// Between events every system of the toolkit is linear and time invariant with harmonic forcing
/// (also with stuck contacts and stuck clutches: lambda is linear in the state, see ModeFlow), so
/// in the augmented state z = (y, 1, cos_k, sin_k ...) a phase is z' = A z and
/// z(t + dt) = e^{A dt} z(t) exactly. The root functions of the engine are linear functionals
/// r = R z. The integrator samples r every h = sample step with the cached transition e^{A h}
/// and locates roots by a bracketing method that cannot skip a root that the sample spacing
/// resolves: a sign change between samples, or a dip (the derivative R A z changes sign between
/// two samples and the extremum lies on the far side of zero). Inside a sample interval the
/// flow is the Taylor series sum_k tau^k A^k z / k! (|tau| * rho(A) <= pi/4, so about 15 terms
/// reach round-off), on which the root is bisected to round-off in time.
/// Same calling pattern as CvodeIntegrator (reinit, advance, rootsFound, dky, stop time).

#include <Eigen/Core>
#include <Eigen/SparseCore>
#include <vector>

#include "impactkit/core/integrators/cvode_integrator.hpp"

namespace impactkit::core {

/// The linear dynamics of one mode in the augmented state: generator, sampling step and the
/// cached transition over one sampling step. Build once per mode and reuse across phases.
struct LinearMode {
  Eigen::MatrixXd A;           ///< generator of z' = A z (N x N)
  double sample_step = 0.0;    ///< h = min(pi / (4 rho(A)), max_step)
  Eigen::MatrixXd transition;  ///< e^{A h} (Eigen's scaling and squaring Pade)
  /// Large modes whose generator decouples (the modal Galerkin beam in free flight: one 2 x 2
  /// block per mode and per state, plus the harmonics' columns) have a transition with the same
  /// block pattern. Then `sparse` is set and A and e^{A h} are also kept as their exact nonzeros
  /// (row-major): the integrator's products cost O(nonzeros) instead of O(N^2). It is the same
  /// matrix, so the flow is the same to round-off (only the order of the sums differs); below
  /// kSparseMinSize or above kSparseMaxDensity the dense products (bit for bit as before) run.
  bool sparse = false;
  Eigen::SparseMatrix<double, Eigen::RowMajor> A_sparse, transition_sparse;
  static constexpr int kSparseMinSize = 48;
  static constexpr double kSparseMaxDensity = 0.25;

  /// rho(A) is the spectral radius (largest |eigenvalue|): within h the slowest possible sign
  /// change of a root function's derivative is a quarter period of the fastest mode, so one
  /// sample interval holds at most one extremum of a single-frequency component.
  /// max_step > 0 bounds h further (0 = no bound); with rho(A) = 0 and no bound h = 1.
  [[nodiscard]] static LinearMode make(Eigen::MatrixXd A, double max_step);
};

class ExactIntegrator {
 public:
  using Status = CvodeIntegrator::Status;

  /// dimension: size of the state y the caller sees (the head of z); roots >= 0.
  ExactIntegrator(int dimension, int roots);

  /// The next phase: its mode (kept by reference: the caller's cache owns it and keeps it alive
  /// for the phase) and its root rows (roots x N, r = R z). Call before reinit().
  void setPhase(const LinearMode& mode, Eigen::MatrixXd root_rows);
  /// Starts the phase at (t0, z0); z0 has N entries (y0 and the augmented tail).
  void reinit(double t0, const Eigen::Ref<const Eigen::VectorXd>& z0);
  /// -1 decreasing only, +1 increasing only, 0 both (as CVODE).
  void setRootDirections(const std::vector<int>& directions);
  /// advance() will not pass t_stop (cleared once reached).
  void setStopTime(double t_stop);

  /// Integrates towards t_out; writes the time and y (the head of z) where it stopped.
  Status advance(double t_out, double& t, Eigen::Ref<Eigen::VectorXd> y);
  [[nodiscard]] const std::vector<int>& rootsFound() const { return roots_found_; }
  /// k-th derivative (k = 0, 1) of y at t, exact; t should lie in the last interval.
  void dky(double t, int k, Eigen::Ref<Eigen::VectorXd> out) const;
  /// The first time in the last interval [t_prev, t_n] at which root function i comes down to
  /// `level` (r_i - level > 0 at t_prev and <= 0 at the returned time), bisected to round-off on
  /// the closed form; NaN if r_i - level does not change sign from > 0 to <= 0 over the interval.
  /// The engine moves an impact from the root of g_i + root_offset to g_i = 0 with it: one scalar
  /// polynomial per bisection step instead of the whole state (dky).
  [[nodiscard]] double levelCrossing(int i, double level) const;
  [[nodiscard]] double internalTime() const { return t_n_; }
  [[nodiscard]] double lastStepSize() const { return t_n_ - t_prev_; }
  /// steps = sample intervals, root_evaluations = evaluations of R z (samples and bisection),
  /// reinitialisations = phases; rhs and Jacobian evaluations stay 0.
  [[nodiscard]] IntegratorStatistics statistics() const { return stats_; }
  [[nodiscard]] int dimension() const { return n_; }

 private:
  /// r = R z and d = R A z (dense or sparse products as the mode says).
  void rootRows(const Eigen::VectorXd& z, Eigen::VectorXd& r, Eigen::VectorXd& d) const;
  /// Taylor coefficients K_k = A^k z_a / k! of the flow from (t_a, z_a) over |tau| <= h.
  void expand(const Eigen::VectorXd& z_a) const;
  /// z(t_a + tau) from the current expansion.
  void flowAt(double tau, Eigen::VectorXd& z) const;
  [[nodiscard]] double rootAt(int i, double tau) const;
  [[nodiscard]] double rootRateAt(int i, double tau) const;
  [[nodiscard]] bool crossed(int i, double before, double after) const;
  /// -1: root i has a minimum between the samples with both values above zero and may dip below
  /// (searched for roots that may decrease), +1: a maximum below zero (roots that may increase),
  /// 0: neither.
  [[nodiscard]] int dip(int i, double r_a, double r_b, double d_a, double d_b) const;
  /// Searches (0, tau_b] of the interval expanded at the current start for the earliest root.
  /// Returns its tau (the upper end of the final bracket) or a negative value if none.
  double searchInterval(double tau_b, const Eigen::VectorXd& r_a, const Eigen::VectorXd& r_b,
                        const Eigen::VectorXd& d_a, const Eigen::VectorXd& d_b);

  int n_ = 0, nroots_ = 0;
  const LinearMode* mode_ = nullptr;
  Eigen::MatrixXd R_, RA_;
  Eigen::SparseMatrix<double, Eigen::RowMajor> R_sparse_, RA_sparse_;  // when mode_->sparse
  std::vector<int> dirs_;
  std::vector<int> roots_found_;
  double t_prev_ = 0.0, t_n_ = 0.0;
  Eigen::VectorXd z_prev_, z_n_, z_b_, r_a_, r_b_, d_a_, d_b_, work_;
  bool has_stop_ = false;
  double t_stop_ = 0.0;
  // Expansion of the last interval (mutable: dky is const like CVODE's).
  mutable Eigen::MatrixXd taylor_;                 // N x terms
  mutable Eigen::MatrixXd root_poly_, rate_poly_;  // roots x terms: R K_k and R A K_k
  mutable Eigen::VectorXd dky_work_;
  mutable int terms_ = 0;
  mutable double t_a_ = 0.0;
  mutable bool expanded_ = false;
  IntegratorStatistics stats_;
};

}  // namespace impactkit::core
