#pragma once
/// \file
/// \brief CvodeIntegrator: one RAII owner of everything SUNDIALS CVODE needs for a smooth phase
/// (SUNContext, N_Vector, CVODE memory, dense SUNMatrix and dense linear solver), with root
/// finding, stop times and dense output. CVODE types stay behind a pimpl.
///
/// For a linear smooth phase (the toolkit's systems, eq. 1 between events) the engine hands over
/// the phase's constant Jacobian (setJacobian): CVODE then copies it instead of building it by 2n
/// difference quotients of the right-hand side. A stop flag (setStopFlag) is polled by every
/// callback (right-hand side, roots, Jacobian), so that one long CVode call ends within one
/// callback of the flag being set: advance() then throws RunStopped.

#include <Eigen/Core>
#include <atomic>
#include <functional>
#include <memory>
#include <stdexcept>
#include <vector>

#include "impactkit/core/integrators/integrator_options.hpp"
#include "impactkit/laws/errors.hpp"

namespace impactkit::core {

/// A CVODE failure (flag and CVODE's own message, with the time).
class IntegratorError : public laws::NumericalError {
 public:
  using laws::NumericalError::NumericalError;
};

/// The run's stop flag (RunHooks::stop, a SIGINT/SIGTERM) was seen inside the integrator: the
/// integration ended at `t` (the last accepted step), nothing after it is valid. Not a numerical
/// failure: the caller reports it as an interrupted run.
class RunStopped : public std::runtime_error {
 public:
  RunStopped(const std::string& message, double t) : std::runtime_error(message), t_(t) {}
  [[nodiscard]] double t() const { return t_; }

 private:
  double t_;
};

/// Counters over the integrator's whole life (summed across reinitialisations).
struct IntegratorStatistics {
  long steps = 0;
  long rhs_evaluations = 0;
  long root_evaluations = 0;
  long jacobian_evaluations = 0;
  long reinitialisations = 0;
};

class CvodeIntegrator {
 public:
  /// y' = rhs(t, y). Must not throw (a throw is caught and reported as an IntegratorError).
  using RhsFunction = std::function<void(double t, const Eigen::Ref<const Eigen::VectorXd>& y,
                                         Eigen::Ref<Eigen::VectorXd> ydot)>;
  /// The root functions r(t, y) (roots = zero crossings).
  using RootFunction = std::function<void(double t, const Eigen::Ref<const Eigen::VectorXd>& y,
                                          Eigen::Ref<Eigen::VectorXd> r)>;

  enum class Status { ReachedOutput, Root, StopTime };

  /// dimension >= 1 state components, roots >= 0 root functions. The integrator is not usable
  /// before reinit().
  CvodeIntegrator(int dimension, int roots, const IntegratorOptions& options, RhsFunction rhs,
                  RootFunction root);
  ~CvodeIntegrator();
  CvodeIntegrator(CvodeIntegrator&&) noexcept;
  CvodeIntegrator& operator=(CvodeIntegrator&&) noexcept;
  CvodeIntegrator(const CvodeIntegrator&) = delete;
  CvodeIntegrator& operator=(const CvodeIntegrator&) = delete;

  /// Restarts the integration at (t0, y0) (CVodeInit the first time, CVodeReInit afterwards):
  /// the method restarts at order 1, so the state may jump (impacts, projections).
  void reinit(double t0, const Eigen::Ref<const Eigen::VectorXd>& y0);
  /// Per-root crossing direction: -1 decreasing only, +1 increasing only, 0 both.
  void setRootDirections(const std::vector<int>& directions);
  /// CVODE will not step past t_stop (cleared by CVODE once reached).
  void setStopTime(double t_stop);
  /// The Jacobian d rhs / d y, constant over the phases that follow (a linear right-hand side),
  /// n x n; nullptr: CVODE's own difference quotients. Not copied: it must stay valid (and
  /// unchanged) until the next call. Takes effect at the next reinit().
  void setJacobian(const Eigen::MatrixXd* jacobian);
  /// Polled by every CVODE callback (relaxed load); once true the callback fails and advance()
  /// throws RunStopped. nullptr: never stopped.
  void setStopFlag(const std::atomic<bool>* stop);

  /// Integrates towards t_out; returns why it stopped and writes the time and state there.
  Status advance(double t_out, double& t, Eigen::Ref<Eigen::VectorXd> y);
  /// After Status::Root: rootsFound()[i] != 0 for the roots found (sign = direction).
  [[nodiscard]] const std::vector<int>& rootsFound() const;
  /// k-th derivative of the interpolant at t (t within the last step).
  void dky(double t, int k, Eigen::Ref<Eigen::VectorXd> out) const;
  /// The integrator's internal time t_n and last step size h_u: the interpolant is valid on
  /// [t_n - h_u, t_n].
  [[nodiscard]] double internalTime() const;
  [[nodiscard]] double lastStepSize() const;

  [[nodiscard]] IntegratorStatistics statistics() const;
  [[nodiscard]] int dimension() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace impactkit::core
