// simulateObserver and simulateSlave are defined with the engine (hybrid_engine.cpp); the gate's
// options are here.
#include "impactkit/core/engine/slave_simulation.hpp"

#include <Eigen/Cholesky>
#include <cmath>

#include "impactkit/laws/errors.hpp"

namespace impactkit::core {

GatingKind gatingKindFromString(const std::string& name) {
  if (name == "none") return GatingKind::None;
  if (name == "window") return GatingKind::Window;
  throw laws::InputError("slave_options.gating.kind",
                         "unknown gating '" + name + "' (expected none or window)");
}

bool gatingSwitchFromString(const std::string& value, const std::string& field) {
  if (value == "on") return true;
  if (value == "off") return false;
  throw laws::InputError(field, "'" + value + "' is not on or off");
}

const char* toString(GateAction action) {
  switch (action) {
    case GateAction::Moved:
      return "moved";
    case GateAction::Filled:
      return "filled";
    case GateAction::MoveDropped:
      return "move_dropped";
    case GateAction::None:
      break;
  }
  return "none";
}

std::string toString(GatingKind kind) {
  return kind == GatingKind::Window ? "window" : "none";
}

void validateGating(const GatingOptions& gating, const LinearLagrangianSystem& system) {
  if (!(std::isfinite(gating.ratio) && gating.ratio > 0.0))
    throw laws::InputError("slave_options.gating.ratio", "must be a finite number > 0");
  if (!(std::isfinite(gating.floor) && gating.floor >= 0.0))
    throw laws::InputError("slave_options.gating.floor", "must be a finite number >= 0");
  if (gating.memory < 1) throw laws::InputError("slave_options.gating.memory", "must be >= 1");
  if (gating.reopen_after < 0)
    throw laws::InputError("slave_options.gating.reopen_after", "must be >= 0");
  if (!(std::isfinite(gating.sync_v) && gating.sync_v >= 0.0))
    throw laws::InputError("slave_options.gating.sync_v", "must be a finite number >= 0");
  if (gating.move && gating.kind != GatingKind::Window)
    throw laws::InputError("slave_options.gating.move", "moved times need the window gate");
  if (gating.fill && gating.kind != GatingKind::Window)
    throw laws::InputError("slave_options.gating.fill", "filled-in misses need the window gate");
  if (gating.kind == GatingKind::Window) {
    const Eigen::LLT<Eigen::MatrixXd> llt(system.K());
    if (llt.info() != Eigen::Success)
      throw laws::InputError("slave_options.gating.kind",
                             "the window gate needs a positive definite stiffness K (its window "
                             "is sqrt(2 V W_i^T K^-1 W_i))");
  }
}

}  // namespace impactkit::core
