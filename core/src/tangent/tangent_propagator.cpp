#include "impactkit/core/tangent/tangent_propagator.hpp"

#include "impactkit/laws/errors.hpp"

namespace impactkit::core {

struct TangentPropagator::Impl {
  Eigen::VectorXd x;
  double t = 0.0;
  TangentStep step;
};

void validateTangentOptions(const TangentOptions&) {}

TangentPropagator::TangentPropagator(const LinearLagrangianSystem&, const Eigen::VectorXd&, double,
                                     const TangentOptions&)
    : impl_(std::make_unique<Impl>()) {
  throw laws::NumericalError("tangent: not implemented yet");
}
TangentPropagator::~TangentPropagator() = default;
TangentPropagator::TangentPropagator(TangentPropagator&&) noexcept = default;
TangentPropagator& TangentPropagator::operator=(TangentPropagator&&) noexcept = default;
void TangentPropagator::advanceTo(double, Eigen::MatrixXd&) {}
const Eigen::VectorXd& TangentPropagator::state() const {
  return impl_->x;
}
double TangentPropagator::time() const {
  return impl_->t;
}
int TangentPropagator::dimension() const {
  return static_cast<int>(impl_->x.size());
}
const TangentStep& TangentPropagator::lastStep() const {
  return impl_->step;
}
bool TangentPropagator::inPersistentContact() const {
  return false;
}

FundamentalMatrixResult fundamentalMatrix(const LinearLagrangianSystem&, const Eigen::VectorXd&,
                                          double, double, const TangentOptions&) {
  throw laws::NumericalError("tangent: not implemented yet");
}

}  // namespace impactkit::core
