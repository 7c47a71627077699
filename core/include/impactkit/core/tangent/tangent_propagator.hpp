#pragma once
/// \file
/// \brief Tangent dynamics of the master through impacts: the fundamental matrix Phi(t1, t0) =
/// d x(t1) / d x(t0) of the event-driven flow map, x = (q, u), and a stateful propagator for
/// long runs (Lyapunov spectra). docs/tangent.md.
///
/// The trajectory is the master engine's (the same run as `impactkit simulate`, the same event
/// resolution): the engine reports each smooth phase and each event instant to the
/// propagator, which multiplies the tangent by the phase's exact transition e^{A_xx tau} (the
/// (q, u) block of ModeFlow::transition, the constrained generator on a stuck set J) and by the
/// event's saltation matrix (saltation.hpp). Liouville: det Phi = exp(int tr A_xx dt) prod det S_k.

#include <Eigen/Core>
#include <array>
#include <memory>
#include <string>
#include <vector>

#include "impactkit/core/integrators/integrator_options.hpp"
#include "impactkit/core/model/linear_lagrangian_system.hpp"
#include "impactkit/core/tangent/saltation.hpp"
#include "impactkit/laws/enum_names.hpp"

namespace impactkit::core {

/// What to do when an event's map is not differentiable (TangentFlag).
enum class NonDifferentiableAction {
  Flag,  ///< record the flags in the event (and the result) and go on with (T1) as computed
  Throw  ///< throw laws::NumericalError naming the time and the reason
};

struct TangentOptions {
  /// The master run. integrator.kind: Exact (default), the exact tangent: each phase's
  /// e^{A_xx tau}; Cvode: the engine's CVODE run, and the variational equations
  /// dPhi/dt = A_xx Phi of each phase integrated by CVODE with the same IntegratorOptions (the
  /// cross-check of the exact tangent); TimeStep throws laws::InputError at
  /// "tangent.simulation.integrator.kind". dt_output is not used (the propagator stops only
  /// where it is asked to and at events).
  SimulationOptions simulation = [] {
    SimulationOptions s;
    s.integrator.kind = IntegratorKind::Exact;
    return s;
  }();
  /// An impact with |gamma_i-| below grazing_tolerance times the run's velocity scale (the
  /// engine's: the largest impact velocity so far, or |gamma(0)|) is flagged kTangentGrazing;
  /// so is an opening with |lambda_i'| <= grazing_tolerance |force row of i| |A z| (the natural
  /// bound of lambda_i' = (force row) A z in the mode before).
  double grazing_tolerance = 1e-6;
  /// Complementarity pairs with both members below degeneracy_tolerance (relative, see
  /// impactLawJacobian) flag kTangentLcpDegenerate.
  double degeneracy_tolerance = 1e-9;
  /// Two impacts of different contacts closer in time than this (simulated seconds) whose
  /// normalised coupling |G_ij| / sqrt(G_ii G_jj) exceeds coupling_tolerance flag
  /// kTangentSimultaneous.
  double simultaneity_tolerance = 1e-9;
  /// Contacts i, j are coupled where |G_ij| > coupling_tolerance sqrt(G_ii G_jj). Impacts at one
  /// instant flag kTangentSimultaneous if two of them lie in one block of the closed set that
  /// the coupling graph connects; otherwise the impact map does not depend on their order and
  /// S is the product of the blocks' saltation matrices (docs/tangent.md).
  double coupling_tolerance = 1e-12;
  /// Simultaneous impacts on uncoupled blocks: the products of the blocks' saltation matrices in
  /// every order of the impacts must agree to order_tolerance relative (max |S_a - S_b| /
  /// max(1, max |S_a|)); otherwise the flow map has a corner (the field's jump at one impact acts
  /// on the other block between the two, e.g. through a velocity coupling in C) and the event
  /// is flagged kTangentSimultaneous. Round-off of equal products is ~1e-15.
  double order_tolerance = 1e-9;
  NonDifferentiableAction on_nondifferentiable = NonDifferentiableAction::Flag;
  /// Keep each event's 2f x 2f saltation matrix in TangentEvent::S (false: S is left empty,
  /// det and log|det| are kept; for long runs).
  bool keep_saltation_matrices = true;
};

/// Throws laws::InputError with the path "tangent.<member>" unless the options are usable
/// (the simulation options as validateSimulationOptions, under "tangent.simulation.").
void validateTangentOptions(const TangentOptions& options);

enum class TangentEventKind {
  Impact,   ///< an impact (Newton or Poisson) that leaves no contact newly stuck
  Capture,  ///< an impact (plastic or the Zeno cut of an accumulation) after which contacts
            ///< stick: S singular, the constrained directions are lost (exponents -infinity)
  Opening,  ///< a stuck contact's force reached zero: S = I up to round-off
  Other     ///< an engine instant without a differentiable reset (a grazing touch, a closure
            ///< without impact): S from (T1) where it applies, identity otherwise; flagged
};

/// The names of TangentEventKind (laws/enum_names.hpp): "impact", "capture", "opening", "other".
constexpr auto enumNames(TangentEventKind) {
  using N = laws::EnumName<TangentEventKind>;
  return std::array{N{TangentEventKind::Impact, "impact"}, N{TangentEventKind::Capture, "capture"},
                    N{TangentEventKind::Opening, "opening"}, N{TangentEventKind::Other, "other"}};
}
[[nodiscard]] std::string toString(TangentEventKind kind);
/// "grazing, simultaneous impacts, degenerate LCP active set" for the TangentFlag bits set
/// (empty for kTangentDifferentiable).
[[nodiscard]] std::string tangentFlagNames(unsigned flags);

/// One event instant of the master as the tangent saw it.
struct TangentEvent {
  double t = 0.0;
  TangentEventKind kind = TangentEventKind::Other;
  std::vector<int> contacts;  ///< the contacts whose guard fired (impacting, or opening)
  std::vector<int> closed;    ///< an impact's closed set J (the law acted on it); else empty
  std::vector<int> captured;  ///< contacts stuck after the event that were not before
  std::vector<int> opened;    ///< contacts stuck before the event that are not after
  Eigen::MatrixXd S;          ///< the saltation matrix (empty unless keep_saltation_matrices)
  double det_S = 1.0;
  double log_abs_det_S = 0.0;  ///< log|det S| (-infinity for a capture)
  /// int tr(A_xx) dt over the smooth phase(s) since the previous event (or the start).
  double trace_integral_before = 0.0;
  unsigned flags = kTangentDifferentiable;  ///< TangentFlag bits
  [[nodiscard]] bool capture() const { return kind == TangentEventKind::Capture; }
  [[nodiscard]] bool differentiable() const { return flags == kTangentDifferentiable; }
};

struct FundamentalMatrixResult {
  Eigen::VectorXd x1;   ///< the state at t1 (2f)
  Eigen::MatrixXd Phi;  ///< d x(t1) / d x(t0), 2f x 2f
  std::vector<TangentEvent> events;
  double sum_log_abs_det_S = 0.0;           ///< sum of log|det S_k| (-infinity after a capture)
  double trace_integral = 0.0;              ///< int_{t0}^{t1} tr(A_xx) dt over the phases
  unsigned flags = kTangentDifferentiable;  ///< OR of the events' flags
  [[nodiscard]] bool differentiable() const { return flags == kTangentDifferentiable; }
};

/// \brief Phi(t1, t0) = dx(t1)/dx(t0) of the master's event-driven flow map from x0 = (q0, u0)
/// at t0 to t1 > t0 (the engine's trajectory; t0 = 0 is exactly simulateMaster's run).
/// Throws laws::InputError (bad x0, t1 <= t0, options), SimulationError as the engine, and
/// laws::NumericalError on a non-differentiable event with NonDifferentiableAction::Throw.
[[nodiscard]] FundamentalMatrixResult fundamentalMatrix(const LinearLagrangianSystem& system,
                                                        const Eigen::VectorXd& x0, double t0,
                                                        double t1,
                                                        const TangentOptions& options = {});

/// What one advanceTo covered.
struct TangentStep {
  double t_from = 0.0, t_to = 0.0;
  std::vector<TangentEvent> events;  ///< the events in (t_from, t_to] (t0's own at the first)
  double trace_integral = 0.0;       ///< int tr(A_xx) dt over [t_from, t_to]
  double sum_log_abs_det_S = 0.0;    ///< over `events` (-infinity if one is a capture)
  bool captured = false;             ///< some event was a capture
  unsigned flags = kTangentDifferentiable;
};

/// \brief The master engine and its tangent, stepped on demand: advanceTo(t, Q) runs the
/// master from time() to t and replaces Q (2f x k) by Phi(t, time()) Q. One engine for the
/// whole life of the propagator (contact states, accumulation tracking and velocity scale carry
/// over, as in one long simulateMaster run).
class TangentPropagator {
 public:
  TangentPropagator(const LinearLagrangianSystem& system, const Eigen::VectorXd& x0, double t0,
                    const TangentOptions& options = {});
  ~TangentPropagator();
  TangentPropagator(TangentPropagator&&) noexcept;
  TangentPropagator& operator=(TangentPropagator&&) noexcept;

  /// Runs to t >= time(); Q (2f rows) becomes Phi(t, time()) Q. Throws laws::InputError if
  /// t < time() or Q has the wrong number of rows.
  void advanceTo(double t, Eigen::MatrixXd& Q);
  /// The state (q, u) at time() (2f).
  [[nodiscard]] const Eigen::VectorXd& state() const;
  [[nodiscard]] double time() const;
  /// 2f.
  [[nodiscard]] int dimension() const;
  /// What the last advanceTo covered: its events, trace integral, saltation log-dets, captures.
  [[nodiscard]] const TangentStep& lastStep() const;
  /// Whether some contact is stuck at time() (the tangent lives on the constraint manifold).
  [[nodiscard]] bool inPersistentContact() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace impactkit::core
