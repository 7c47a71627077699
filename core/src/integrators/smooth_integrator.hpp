#pragma once
// Private to impactkit::core: the smooth-phase integrator as the event-driven engine sees it,
// with two implementations: CVODE (IntegratorKind::Cvode) and the closed-form flow
// (IntegratorKind::Exact). The engine talks only to this interface; for the exact integrator it
// also hands over each phase's linear dynamics (ExactSmoothIntegrator::setPhase) before reinit.

#include <functional>
#include <utility>

#include "impactkit/core/integrators/cvode_integrator.hpp"
#include "impactkit/core/integrators/exact_integrator.hpp"

namespace impactkit::core::detail {

class SmoothIntegrator {
 public:
  using Status = CvodeIntegrator::Status;
  SmoothIntegrator() = default;
  SmoothIntegrator(const SmoothIntegrator&) = delete;
  SmoothIntegrator& operator=(const SmoothIntegrator&) = delete;
  virtual ~SmoothIntegrator() = default;

  virtual void reinit(double t0, const Eigen::Ref<const Eigen::VectorXd>& y0) = 0;
  virtual void setRootDirections(const std::vector<int>& directions) = 0;
  virtual void setStopTime(double t_stop) = 0;
  virtual Status advance(double t_out, double& t, Eigen::Ref<Eigen::VectorXd> y) = 0;
  [[nodiscard]] virtual const std::vector<int>& rootsFound() const = 0;
  virtual void dky(double t, int k, Eigen::Ref<Eigen::VectorXd> out) const = 0;
  [[nodiscard]] virtual double internalTime() const = 0;
  [[nodiscard]] virtual double lastStepSize() const = 0;
  [[nodiscard]] virtual IntegratorStatistics statistics() const = 0;
  /// CVODE only (no-ops for the exact flow, whose phases are closed forms): the phase's
  /// constant Jacobian (CvodeIntegrator::setJacobian) and the stop flag polled by its callbacks.
  virtual void setJacobian(const Eigen::MatrixXd* /*jacobian*/) {}
  virtual void setStopFlag(const std::atomic<bool>* /*stop*/) {}
};

class CvodeSmoothIntegrator final : public SmoothIntegrator {
 public:
  explicit CvodeSmoothIntegrator(CvodeIntegrator integrator) : c_(std::move(integrator)) {}
  void reinit(double t0, const Eigen::Ref<const Eigen::VectorXd>& y0) override {
    c_.reinit(t0, y0);
  }
  void setRootDirections(const std::vector<int>& d) override { c_.setRootDirections(d); }
  void setStopTime(double t_stop) override { c_.setStopTime(t_stop); }
  Status advance(double t_out, double& t, Eigen::Ref<Eigen::VectorXd> y) override {
    return c_.advance(t_out, t, y);
  }
  [[nodiscard]] const std::vector<int>& rootsFound() const override { return c_.rootsFound(); }
  void dky(double t, int k, Eigen::Ref<Eigen::VectorXd> out) const override { c_.dky(t, k, out); }
  [[nodiscard]] double internalTime() const override { return c_.internalTime(); }
  [[nodiscard]] double lastStepSize() const override { return c_.lastStepSize(); }
  [[nodiscard]] IntegratorStatistics statistics() const override { return c_.statistics(); }
  void setJacobian(const Eigen::MatrixXd* jacobian) override { c_.setJacobian(jacobian); }
  void setStopFlag(const std::atomic<bool>* stop) override { c_.setStopFlag(stop); }

 private:
  CvodeIntegrator c_;
};

/// The closed-form flow. reinit(t0, y0) completes y0 with the augmented tail (1, cos, sin ...)
/// at t0 through `tail`, so that the engine's state layout stays the same for both integrators.
class ExactSmoothIntegrator final : public SmoothIntegrator {
 public:
  using Tail = std::function<void(double t, Eigen::Ref<Eigen::VectorXd> tail)>;
  ExactSmoothIntegrator(int dimension, int roots, Tail tail)
      : e_(dimension, roots), tail_(std::move(tail)) {}
  /// The dynamics of the next phase (see ExactIntegrator::setPhase).
  void setPhase(const LinearMode& mode, Eigen::MatrixXd root_rows) {
    e_.setPhase(mode, std::move(root_rows));
    z0_.resize(mode.A.rows());
  }
  /// See ExactIntegrator::levelCrossing.
  [[nodiscard]] double levelCrossing(int i, double level) const {
    return e_.levelCrossing(i, level);
  }
  void reinit(double t0, const Eigen::Ref<const Eigen::VectorXd>& y0) override {
    z0_.head(y0.size()) = y0;
    tail_(t0, z0_.tail(z0_.size() - y0.size()));
    e_.reinit(t0, z0_);
  }
  void setRootDirections(const std::vector<int>& d) override { e_.setRootDirections(d); }
  void setStopTime(double t_stop) override { e_.setStopTime(t_stop); }
  Status advance(double t_out, double& t, Eigen::Ref<Eigen::VectorXd> y) override {
    return e_.advance(t_out, t, y);
  }
  [[nodiscard]] const std::vector<int>& rootsFound() const override { return e_.rootsFound(); }
  void dky(double t, int k, Eigen::Ref<Eigen::VectorXd> out) const override { e_.dky(t, k, out); }
  [[nodiscard]] double internalTime() const override { return e_.internalTime(); }
  [[nodiscard]] double lastStepSize() const override { return e_.lastStepSize(); }
  [[nodiscard]] IntegratorStatistics statistics() const override { return e_.statistics(); }

 private:
  ExactIntegrator e_;
  Tail tail_;
  Eigen::VectorXd z0_;
};

}  // namespace impactkit::core::detail
