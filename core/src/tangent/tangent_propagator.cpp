// The tangent of the master's event-driven flow map (tangent_propagator.hpp, docs/tangent.md):
// a consumer of the engine's smooth phases and event records (detail::MasterObserver).

#include "impactkit/core/tangent/tangent_propagator.hpp"

#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <sstream>

#include "engine/hybrid_engine.hpp"
#include "impactkit/core/engine/master_simulation.hpp"
#include "impactkit/core/integrators/cvode_integrator.hpp"
#include "impactkit/laws/errors.hpp"

namespace impactkit::core {

std::string toString(TangentEventKind kind) {
  return std::string(laws::enumName(kind));
}

std::string tangentFlagNames(unsigned flags) {
  std::string s;
  auto add = [&](unsigned bit, const char* name) {
    if ((flags & bit) == 0) return;
    if (!s.empty()) s += ", ";
    s += name;
  };
  add(kTangentGrazing, "grazing");
  add(kTangentSimultaneous, "simultaneous impacts");
  add(kTangentLcpDegenerate, "degenerate LCP active set");
  return s;
}

namespace {

bool isIn(const std::vector<int>& v, int i) {
  return std::find(v.begin(), v.end(), i) != v.end();
}

Eigen::VectorXd joinState(const Eigen::VectorXd& q, const Eigen::VectorXd& u) {
  Eigen::VectorXd x(q.size() + u.size());
  x << q, u;
  return x;
}

}  // namespace

void validateTangentOptions(const TangentOptions& options) {
  try {
    validateSimulationOptions(options.simulation);
  } catch (const laws::InputError& e) {
    throw laws::InputError("tangent.simulation." + e.field(), e.message());
  }
  if (options.simulation.integrator.kind == IntegratorKind::TimeStep) {
    throw laws::InputError(
        "tangent.simulation.integrator.kind",
        "the tangent dynamics needs an event-driven integrator (exact or cvode)");
  }
  auto check = [](double v, const char* name) {
    if (!std::isfinite(v) || v < 0.0)
      throw laws::InputError(std::string("tangent.") + name, "must be finite and >= 0");
  };
  check(options.grazing_tolerance, "grazing_tolerance");
  check(options.degeneracy_tolerance, "degeneracy_tolerance");
  check(options.simultaneity_tolerance, "simultaneity_tolerance");
  check(options.coupling_tolerance, "coupling_tolerance");
  check(options.order_tolerance, "order_tolerance");
}

struct TangentPropagator::Impl final : detail::MasterObserver {
  Impl(const LinearLagrangianSystem& system, const TangentOptions& options)
      : sys(system), opt(options), f(system.dofs()), n(2 * system.dofs()) {}

  const LinearLagrangianSystem& sys;
  TangentOptions opt;
  int f = 0, n = 0;
  std::unique_ptr<detail::HybridEngine> engine;
  std::map<std::vector<bool>, std::unique_ptr<ModeFlow>> modes;
  std::vector<bool> stuck;       // the current mode
  double t_tangent = 0.0;        // time up to which the tangent has been propagated
  double t_start = 0.0;          // t0
  Eigen::MatrixXd* Q = nullptr;  // the tangent being advanced (advanceTo)
  Eigen::MatrixXd pending;       // the saltation of the start instant, before the first advance
  bool has_pending = false;
  bool fresh = true;  // no advanceTo yet
  Eigen::VectorXd x;
  TangentStep step;
  double trace_since_event = 0.0;
  double last_impact_t = -std::numeric_limits<double>::infinity();
  std::vector<int> last_impact_contacts;

  const ModeFlow& mode(const std::vector<bool>& mask) {
    auto it = modes.find(mask);
    if (it == modes.end())
      it = modes.emplace(mask, std::make_unique<ModeFlow>(sys, laws::ContactSet::fromMask(mask)))
               .first;
    return *it->second;
  }

  void apply(const Eigen::MatrixXd& S) {
    if (Q != nullptr) {
      *Q = S * *Q;
    } else {
      pending = has_pending ? Eigen::MatrixXd(S * pending) : S;
      has_pending = true;
    }
  }

  // The CVODE tangent: the variational equations dQ/dt = A_xx Q of the phase's mode integrated
  // by CVODE (the engine's IntegratorOptions), one column after the other in one state vector.
  std::unique_ptr<CvodeIntegrator> variational;
  Eigen::Index variational_cols = 0;
  Eigen::MatrixXd A_phase;

  void integrateVariational(double t0, double t1, Eigen::MatrixXd& Y) {
    const Eigen::Index k = Y.cols();
    if (!variational || variational_cols != k) {
      IntegratorOptions io = opt.simulation.integrator;
      if (io.max_step == 0.0) io.max_step = automaticMaxStep(sys);
      variational = std::make_unique<CvodeIntegrator>(
          static_cast<int>(n * k), 0, io,
          [this, k](double, const Eigen::Ref<const Eigen::VectorXd>& y,
                    Eigen::Ref<Eigen::VectorXd> yd) {
            const Eigen::Map<const Eigen::MatrixXd> Ym(y.data(), n, k);
            Eigen::Map<Eigen::MatrixXd> Yd(yd.data(), n, k);
            Yd.noalias() = A_phase * Ym;
          },
          [](double, const Eigen::Ref<const Eigen::VectorXd>&, Eigen::Ref<Eigen::VectorXd>) {});
      variational_cols = k;
    }
    Eigen::VectorXd y = Eigen::Map<const Eigen::VectorXd>(Y.data(), Y.size());
    variational->reinit(t0, y);
    variational->setStopTime(t1);
    double tret = t0;
    const auto status = variational->advance(t1, tret, y);
    if (status == CvodeIntegrator::Status::Root || tret != t1)
      throw laws::NumericalError("tangent: the variational equations stopped before t1");
    Y = Eigen::Map<const Eigen::MatrixXd>(y.data(), n, k);
  }

  void flowed(double t) override {
    const double tau = t - t_tangent;
    if (tau > 0.0) {
      const ModeFlow& m = mode(stuck);
      if (opt.simulation.integrator.kind == IntegratorKind::Cvode) {
        A_phase = m.generator().topLeftCorner(n, n);
        if (Q != nullptr) {
          integrateVariational(t_tangent, t, *Q);
        } else {
          Eigen::MatrixXd Y = has_pending ? pending : Eigen::MatrixXd::Identity(n, n);
          integrateVariational(t_tangent, t, Y);
          pending = Y;
          has_pending = true;
        }
      } else {
        // The (q, u) block of e^{A tau}: the harmonic states of z are not perturbed.
        const Eigen::MatrixXd Phi = m.transition(tau).topLeftCorner(n, n);
        apply(Phi);
      }
      const double tr = m.generator().topLeftCorner(n, n).trace() * tau;
      step.trace_integral += tr;
      trace_since_event += tr;
    }
    t_tangent = t;
  }

  [[nodiscard]] bool coupled(int i, int j) const {
    const Eigen::MatrixXd& G = sys.delassus();
    return std::abs(G(i, j)) > opt.coupling_tolerance * std::sqrt(G(i, i) * G(j, j));
  }

  // The connected components of the coupling graph on J (an edge where coupled(i, j)), each
  // sorted, in the order of their smallest contact.
  [[nodiscard]] std::vector<std::vector<int>> couplingBlocks(const std::vector<int>& J) const {
    std::vector<std::vector<int>> blocks;
    std::vector<bool> seen(J.size(), false);
    for (std::size_t s = 0; s < J.size(); ++s) {
      if (seen[s]) continue;
      std::vector<int> block{J[s]};
      seen[s] = true;
      for (std::size_t k = 0; k < block.size(); ++k)
        for (std::size_t t = 0; t < J.size(); ++t)
          if (!seen[t] && coupled(block[k], J[t])) {
            seen[t] = true;
            block.push_back(J[t]);
          }
      std::sort(block.begin(), block.end());
      blocks.push_back(std::move(block));
    }
    return blocks;
  }

  // Simultaneous impacts on blocks G does not couple: the impact map on J is the composition of
  // the blocks' impacts (Lambda_J of the block-diagonal LCP restricted to each block is the
  // block's own solution), whatever their order. A perturbation separates the impacts in time;
  // in the order `hit` the tangent is the product of the blocks' saltation matrices (T1) taken
  // one after the other through the intermediate states u + M^-1 W_b Lambda_b, each block's
  // guard the gap of its impacting contact (gamma_i- is not changed by the other blocks'
  // impulses, G_ib = 0).
  Eigen::MatrixXd composedSaltation(const detail::MasterEventRecord& r,
                                    const std::vector<const std::vector<int>*>& hit,
                                    const Eigen::VectorXd& x_minus, const Eigen::VectorXd& x_plus,
                                    const std::vector<int>& held) {
    Eigen::MatrixXd S = Eigen::MatrixXd::Identity(n, n);
    Eigen::VectorXd x_cur = x_minus;
    std::vector<bool> mask = r.stuck_before;
    for (std::size_t k = 0; k < hit.size(); ++k) {
      const std::vector<int>& b = *hit[k];
      int guard = -1;
      std::vector<int> held_b;
      for (int c : b) {
        if (isIn(r.impacting, c)) guard = c;
        if (isIn(held, c)) held_b.push_back(c);
      }
      const ImpactJacobian jac =
          impactLawJacobian(r.law, sys.delassus(), r.gamma_minus, laws::ContactSet(b), r.outcome,
                            opt.degeneracy_tolerance, r.velocity_scale, held_b);
      std::vector<bool> mask_next = mask;
      Eigen::VectorXd x_next = x_cur;
      if (k + 1 == hit.size()) {
        mask_next = r.stuck_after;
        x_next = x_plus;
      } else {
        for (int c : b) {
          mask_next[static_cast<std::size_t>(c)] = r.stuck_after[static_cast<std::size_t>(c)];
          x_next.tail(f) += sys.massInverseW().col(c) * r.outcome.Lambda(c);
        }
      }
      const ModeFlow& m_before = mode(mask);
      const ModeFlow& m_after = mode(mask_next);
      S = impactSaltation(sys, r.t, x_cur, x_next, jac, guard, m_before, m_after) * S;
      x_cur = x_next;
      mask = mask_next;
    }
    return S;
  }

  // The flow map near simultaneous impacts on uncoupled blocks is continuous and piecewise
  // smooth, one piece per order of the impact times; it is differentiable iff every order gives
  // the same product (the vector field's jump at one block's impact can act on another block
  // during the interval between them: a velocity coupling through C does). Returns the product
  // in the blocks' order and sets `corner` if some other order differs by more than
  // order_tolerance (relative), or if there are more than kMaxOrderedBlocks blocks to permute.
  static constexpr std::size_t kMaxOrderedBlocks = 5;  // 5! = 120 products at most
  Eigen::MatrixXd orderIndependentSaltation(const detail::MasterEventRecord& r,
                                            const std::vector<std::vector<int>>& blocks,
                                            const Eigen::VectorXd& x_minus,
                                            const Eigen::VectorXd& x_plus,
                                            const std::vector<int>& held, bool& corner) {
    std::vector<const std::vector<int>*> hit;
    for (const auto& b : blocks)
      if (std::any_of(b.begin(), b.end(), [&](int c) { return isIn(r.impacting, c); }))
        hit.push_back(&b);
    const Eigen::MatrixXd S = composedSaltation(r, hit, x_minus, x_plus, held);
    corner = hit.size() > kMaxOrderedBlocks;
    if (corner) return S;
    std::vector<std::size_t> order(hit.size());
    for (std::size_t k = 0; k < order.size(); ++k) order[k] = k;
    const double scale = std::max(1.0, S.cwiseAbs().maxCoeff());
    while (std::next_permutation(order.begin(), order.end())) {
      std::vector<const std::vector<int>*> other;
      for (std::size_t k : order) other.push_back(hit[k]);
      const Eigen::MatrixXd S_other = composedSaltation(r, other, x_minus, x_plus, held);
      if ((S_other - S).cwiseAbs().maxCoeff() > opt.order_tolerance * scale) {
        corner = true;
        break;
      }
    }
    return S;
  }

  void event(const detail::MasterEventRecord& r) override {
    t_tangent = r.t;
    TangentEvent ev;
    ev.t = r.t;
    ev.trace_integral_before = trace_since_event;
    trace_since_event = 0.0;
    for (int i = 0; i < sys.contacts(); ++i) {
      const auto ii = static_cast<std::size_t>(i);
      if (!r.stuck_before[ii] && r.stuck_after[ii]) ev.captured.push_back(i);
      if (r.stuck_before[ii] && !r.stuck_after[ii]) ev.opened.push_back(i);
    }
    const Eigen::VectorXd x_minus = joinState(r.q_minus, r.u_minus);
    const Eigen::VectorXd x_plus = joinState(r.q_plus, r.u_plus);
    const ModeFlow& before = mode(r.stuck_before);
    const ModeFlow& after = mode(r.stuck_after);
    Eigen::MatrixXd S = Eigen::MatrixXd::Identity(n, n);
    unsigned flags = kTangentDifferentiable;
    if (!r.impacting.empty()) {
      ev.contacts = r.impacting;
      ev.closed = r.closed;
      for (int i : r.impacting) {
        if (-r.gamma_minus(i) < opt.grazing_tolerance * r.velocity_scale) flags |= kTangentGrazing;
      }
      for (int i : r.gap_roots) {
        if (!isIn(r.impacting, i)) flags |= kTangentGrazing;  // a touch without an impact
      }
      // Impacts at one instant: their order matters unless each block of the closed set that
      // G couples (a connected component of the coupling graph on J) holds one impacting
      // contact at most; then the impact map is the composition of independent impacts, in
      // any order, and the flow map is differentiable if the saltation products of every
      // order agree (docs/tangent.md, "Simultaneous impacts").
      const std::vector<std::vector<int>> blocks = couplingBlocks(r.closed);
      bool order_independent = true;
      for (const auto& b : blocks) {
        int hits = 0;
        for (int c : b) hits += isIn(r.impacting, c) ? 1 : 0;
        if (hits > 1) order_independent = false;
      }
      if (r.impacting.size() > 1 && !order_independent) flags |= kTangentSimultaneous;
      if (r.t - last_impact_t < opt.simultaneity_tolerance) {
        for (int i : r.impacting)
          for (int j : last_impact_contacts)
            if (i != j && coupled(i, j)) flags |= kTangentSimultaneous;
      }
      // A closed contact that is neither impacting nor stuck (g <= gap_tolerance at this
      // instant) and takes impulse: a simultaneous impact in disguise.
      for (int j : r.closed) {
        if (isIn(r.impacting, j) || r.stuck_before[static_cast<std::size_t>(j)]) continue;
        if (r.outcome.Lambda(j) != 0.0) flags |= kTangentSimultaneous;
      }
      const laws::ContactSet J(r.closed);
      std::vector<int> held;
      for (int j : r.closed)
        if (r.stuck_before[static_cast<std::size_t>(j)]) held.push_back(j);
      const ImpactJacobian jac =
          impactLawJacobian(r.law, sys.delassus(), r.gamma_minus, J, r.outcome,
                            opt.degeneracy_tolerance, r.velocity_scale, held);
      flags |= jac.flags;
      // Contacts captured must be ones the impact left at rest by the law (restitution 0 as
      // applied); any other closure is a grazing one (gamma+ ~ 0 only because gamma- ~ 0).
      for (int c : ev.captured) {
        if (!isIn(r.impacting, c) || r.law.restitution(c) != 0.0) flags |= kTangentGrazing;
      }
      const int guard = r.impacting.front();
      bool zero_rate = false;
      for (int i : r.impacting) zero_rate = zero_rate || std::abs(r.gamma_minus(i)) == 0.0;
      if ((flags & kTangentGrazing) != 0 && zero_rate) {
        S.setIdentity();  // hdot = 0: (T1) has no value
      } else if (r.impacting.size() > 1 && order_independent) {
        bool corner = false;
        S = orderIndependentSaltation(r, blocks, x_minus, x_plus, held, corner);
        if (corner) flags |= kTangentSimultaneous;
      } else if (after.stuck().contains(guard)) {
        S = captureSaltation(sys, r.t, x_minus, x_plus, jac, guard, before, after);
      } else {
        S = impactSaltation(sys, r.t, x_minus, x_plus, jac, guard, before, after);
      }
      ev.kind = ev.captured.empty() ? TangentEventKind::Impact : TangentEventKind::Capture;
      last_impact_t = r.t;
      last_impact_contacts = r.impacting;
    } else if (!r.lambda_roots.empty() && !ev.opened.empty()) {
      ev.contacts = r.lambda_roots;
      int guard = -1;
      for (int i : r.lambda_roots)
        if (isIn(ev.opened, i)) guard = i;
      if (guard < 0) guard = ev.opened.front();
      if (r.lambda_roots.size() > 1 || ev.opened.size() > 1) flags |= kTangentSimultaneous;
      if (!ev.captured.empty()) flags |= kTangentGrazing;
      if (!r.gap_roots.empty()) flags |= kTangentGrazing;
      // The rate of lambda_i against its natural bound |force row| |A z|.
      const Eigen::VectorXd z = before.augment(r.q_minus, r.u_minus, r.t);
      int row = 0;
      for (int a = 0; a < before.stuck().size(); ++a)
        if (before.stuck()[a] == guard) row = a;
      const double bound = before.forceRows().row(row).norm() * (before.generator() * z).norm();
      double hdot = 0.0;
      S = Eigen::MatrixXd::Identity(n, n);
      try {
        S = openingSaltation(sys, r.t, x_minus, guard, before, after, &hdot);
      } catch (const laws::NumericalError&) {
        flags |= kTangentGrazing;
      }
      if (!(std::abs(hdot) > opt.grazing_tolerance * bound)) flags |= kTangentGrazing;
      ev.kind = TangentEventKind::Opening;
    } else {
      // No impact and no opening: a touch of a gap without impact velocity, a contact force
      // that reached zero and stays, or the start instant. Nothing to differentiate unless the
      // mode changed or a guard fired (flagged then).
      // The start instant (the engine's resolution of x0 at t0) is the domain's edge, not an
      // event: a start in persistent contact restricts the tangent to the constraint manifold
      // (S = I there), and is not flagged.
      ev.contacts = r.gap_roots;
      ev.kind = TangentEventKind::Other;
      const bool start = r.gap_roots.empty() && r.lambda_roots.empty() && r.t == t_start;
      if (!start && (!r.gap_roots.empty() || !r.lambda_roots.empty() || !ev.captured.empty() ||
                     !ev.opened.empty()))
        flags |= kTangentGrazing;
    }
    ev.flags = flags;
    ev.det_S = S.partialPivLu().determinant();
    ev.log_abs_det_S = ev.kind == TangentEventKind::Capture
                           ? -std::numeric_limits<double>::infinity()
                           : std::log(std::abs(ev.det_S));
    if (flags != kTangentDifferentiable &&
        opt.on_nondifferentiable == NonDifferentiableAction::Throw) {
      std::ostringstream os;
      os.precision(17);
      os << "tangent: the flow map is not differentiable at the event at t = " << r.t << " ("
         << tangentFlagNames(flags) << ")";
      throw laws::NumericalError(os.str());
    }
    apply(S);
    if (opt.keep_saltation_matrices) ev.S = std::move(S);
    stuck = r.stuck_after;
    step.sum_log_abs_det_S += ev.log_abs_det_S;
    step.captured = step.captured || ev.capture();
    step.flags |= ev.flags;
    step.events.push_back(std::move(ev));
  }
};

TangentPropagator::TangentPropagator(const LinearLagrangianSystem& system,
                                     const Eigen::VectorXd& x0, double t0,
                                     const TangentOptions& options)
    : impl_(std::make_unique<Impl>(system, options)) {
  validateTangentOptions(options);
  const int f = system.dofs();
  if (x0.size() != 2 * f)
    throw laws::InputError("x0", "expected 2f = " + std::to_string(2 * f) + " entries (q, u)");
  if (!x0.allFinite()) throw laws::InputError("x0", "must be finite");
  if (!std::isfinite(t0)) throw laws::InputError("t0", "must be finite");
  detail::EngineSetup setup;
  setup.t0 = t0;
  setup.observer = impl_.get();
  setup.master = InitialState{x0.head(f), x0.tail(f)};
  impl_->stuck.assign(static_cast<std::size_t>(system.contacts()), false);
  impl_->t_tangent = t0;
  impl_->t_start = t0;
  impl_->step.t_from = impl_->step.t_to = t0;
  impl_->engine =
      std::make_unique<detail::HybridEngine>(system, options.simulation, std::move(setup));
  impl_->engine->beginUnscheduled({});
  impl_->x = impl_->engine->engineState().head(2 * f);
}

TangentPropagator::~TangentPropagator() = default;
TangentPropagator::TangentPropagator(TangentPropagator&&) noexcept = default;
TangentPropagator& TangentPropagator::operator=(TangentPropagator&&) noexcept = default;

void TangentPropagator::advanceTo(double t, Eigen::MatrixXd& Q) {
  Impl& p = *impl_;
  if (Q.rows() != p.n)
    throw laws::InputError("Q", "expected 2f = " + std::to_string(p.n) + " rows");
  if (!std::isfinite(t) || t < p.engine->time())
    throw laws::InputError("t", "must be finite and >= the propagator's time");
  // A new step; the first one keeps the start instant's events (resolved in the constructor).
  if (!p.fresh) p.step = TangentStep{};
  p.fresh = false;
  p.step.t_from = p.engine->time();
  if (p.has_pending) {
    Q = p.pending * Q;
    p.has_pending = false;
  }
  p.Q = &Q;
  struct Release {
    Impl& p;
    ~Release() { p.Q = nullptr; }
  } release{p};
  while (!p.engine->advanceToward(t)) {
  }
  p.step.t_to = p.engine->time();
  p.x = p.engine->engineState().head(p.n);
}

const Eigen::VectorXd& TangentPropagator::state() const {
  return impl_->x;
}
double TangentPropagator::time() const {
  return impl_->engine->time();
}
int TangentPropagator::dimension() const {
  return impl_->n;
}
const TangentStep& TangentPropagator::lastStep() const {
  return impl_->step;
}
bool TangentPropagator::inPersistentContact() const {
  const auto& s = impl_->engine->masterStuck();
  return std::any_of(s.begin(), s.end(), [](bool b) { return b; });
}

FundamentalMatrixResult fundamentalMatrix(const LinearLagrangianSystem& system,
                                          const Eigen::VectorXd& x0, double t0, double t1,
                                          const TangentOptions& options) {
  if (!std::isfinite(t1) || !(t1 > t0)) throw laws::InputError("t1", "must be finite and > t0");
  TangentPropagator p(system, x0, t0, options);
  Eigen::MatrixXd Phi = Eigen::MatrixXd::Identity(p.dimension(), p.dimension());
  p.advanceTo(t1, Phi);
  FundamentalMatrixResult r;
  r.x1 = p.state();
  r.Phi = std::move(Phi);
  const TangentStep& s = p.lastStep();
  r.events = s.events;
  r.sum_log_abs_det_S = s.sum_log_abs_det_S;
  r.trace_integral = s.trace_integral;
  r.flags = s.flags;
  return r;
}

}  // namespace impactkit::core
