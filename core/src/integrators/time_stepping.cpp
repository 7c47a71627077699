#include "impactkit/core/integrators/time_stepping.hpp"
#include "impactkit/laws/errors.hpp"

#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "engine/output_schedule.hpp"
#include "impactkit/laws/impact_law.hpp"
#include "impactkit/laws/lcp.hpp"

namespace impactkit::core {

namespace {

std::string timeText(double t) {
  std::ostringstream os;
  os.precision(17);
  os << "t = " << t;
  return os.str();
}

/// Largest contact count of the precomputed closed sets (2^m ContactSets, built once so that no
/// ContactSet is allocated inside the step loop); above it the set is rebuilt when it changes.
constexpr int kCachedSetContacts = 10;

/// A step [t_k, t_k + h) is "a multiple" when t_end / h is within this relative distance of an
/// integer: the last step then ends at t_end exactly; otherwise a shorter last step is added.
constexpr double kStepMultipleTolerance = 1e-9;

/// One trapezoidal (Crank-Nicolson) step of size tau of M u' + C u + K q = F(t), written in
/// second-order form so that M is never inverted:
///   q1 = q0 + tau/2 (u0 + u1),  M (u1 - u0) = tau/2 (F0 + F1) - tau C ubar - tau K qbar,
/// i.e. S u1 = (M - tau/2 C - tau^2/4 K) u0 - tau K q0 + tau/2 (F0 + F1),
///   S = M + tau/2 C + tau^2/4 K (one LU factorization per run and step size).
/// For the error dynamics (F = 0) it satisfies Delta V = -tau vbar^T C vbar exactly
/// (docs/theory.md, "Discrete V for the time stepper").
struct TrapezoidalStep {
  double tau = 0.0;
  Eigen::MatrixXd Pu, Pq, Pf;  // u1 = Pu u0 + Pq q0 + Pf (F0 + F1)

  TrapezoidalStep(const LinearLagrangianSystem& sys, double step) : tau(step) {
    const Eigen::MatrixXd S = sys.M() + 0.5 * tau * sys.C() + 0.25 * tau * tau * sys.K();
    const Eigen::PartialPivLU<Eigen::MatrixXd> lu(S);
    Pu = lu.solve(sys.M() - 0.5 * tau * sys.C() - 0.25 * tau * tau * sys.K());
    Pq = lu.solve(-tau * sys.K());
    const auto f = sys.dofs();
    Pf = lu.solve(0.5 * tau * Eigen::MatrixXd::Identity(f, f));
  }

  /// (q, u) in place; F = F0 + F1, or nullptr for the unforced error dynamics; w: f scratch.
  void apply(Eigen::VectorXd& q, Eigen::VectorXd& u, const Eigen::VectorXd* F,
             Eigen::VectorXd& w) const {
    w.noalias() = Pu * u;
    w.noalias() += Pq * q;
    if (F != nullptr) w.noalias() += Pf * *F;
    q += (0.5 * tau) * (u + w);
    u = w;
  }
};

/// The smooth part of one Moreau-Jean theta step of size h:
///   S (u1 - u0) = h (f_theta - C u0 - K q0 - theta h K u0) + W P,  S = M + theta h C + theta^2 h^2
///   K
/// (from q_theta = q0 + theta h u_theta, u_theta = u0 + theta (u1 - u0)); u1 = u_free + B P with
/// B = S^-1 W, and the constraint velocities gamma1 = gamma_free + Ghat P, Ghat = W^T S^-1 W.
struct MoreauJeanStep {
  double h = 0.0, theta = 0.5;
  Eigen::MatrixXd Au, Aq, Af, B, Ghat;

  MoreauJeanStep(const LinearLagrangianSystem& sys, double step, double th) : h(step), theta(th) {
    const auto f = sys.dofs();
    const Eigen::MatrixXd S = sys.M() + theta * h * sys.C() + theta * theta * h * h * sys.K();
    const Eigen::PartialPivLU<Eigen::MatrixXd> lu(S);
    Au = Eigen::MatrixXd::Identity(f, f) - h * lu.solve(sys.C() + theta * h * sys.K());
    Aq = -h * lu.solve(sys.K());
    Af = lu.solve(h * Eigen::MatrixXd::Identity(f, f));
    B = lu.solve(sys.W());
    Ghat = sys.W().transpose() * B;
    if (sys.C().isApprox(sys.C().transpose(), 0.0)) Ghat = 0.5 * (Ghat + Ghat.transpose()).eval();
  }

  /// w = u_free (the velocity at the step end without impulse).
  void free(const Eigen::VectorXd& q, const Eigen::VectorXd& u, const Eigen::VectorXd* F_theta,
            Eigen::VectorXd& w) const {
    w.noalias() = Au * u;
    w.noalias() += Aq * q;
    if (F_theta != nullptr) w.noalias() += Af * *F_theta;
  }
  /// With w = u1 (impulse added): q1 = q0 + h ((1 - theta) u0 + theta u1), u = u1.
  void finish(Eigen::VectorXd& q, Eigen::VectorXd& u, const Eigen::VectorXd& w) const {
    q += h * ((1.0 - theta) * u + theta * w);
    u = w;
  }
};

class TimeStepper {
 public:
  TimeStepper(const LinearLagrangianSystem& system, const SimulationOptions& options,
              const InitialState* master, const InitialState* slave, const EventLog* log,
              const SlaveOptions& slave_options);
  SimulationResult run(double t_end, const RunHooks& hooks);

 private:
  [[nodiscard]] bool joint() const { return has_master_ && has_slave_; }
  void buildSchemes(double h_last);
  void stepVPreserving(double t0, double h, const TrapezoidalStep& half);
  void stepMoreauJean(double t0, double h, const MoreauJeanStep& mj);
  std::uint64_t masterSet(const Eigen::VectorXd& q, double t);
  std::uint64_t logSet(double t1);
  const laws::ContactSet& contactSet(std::uint64_t mask);
  /// Newton law at velocity level on the set (Moreau-Jean): 0 <= P_A ⊥ gfree_A + Ghat_AA P_A
  /// + E gk_A >= 0 by laws::solveLcp; P (all m) zero off the set.
  void moreauJeanImpulse(const MoreauJeanStep& mj, std::uint64_t mask,
                         const Eigen::VectorXd& restitution, const Eigen::VectorXd& gk,
                         const Eigen::VectorXd& gfree, Eigen::VectorXd& P);
  /// Log entries of one step (master runs): Close/Open where the closed set changes, Impact
  /// where a contact enters the set with an impulse and gamma- < -contact_velocity_tolerance
  /// v_scale. Returns whether anything was appended.
  bool logStep(double tau, std::uint64_t mask, const Eigen::VectorXd& impulse,
               const Eigen::VectorXd& gamma_minus, const Eigen::VectorXd& gamma_plus);
  void slaveBookkeeping(std::uint64_t mask, const Eigen::VectorXd& impulse,
                        const Eigen::VectorXd& gamma_minus, const Eigen::VectorXd& gamma_plus,
                        double t);
  void countInstant(double t);
  void checkFinite(double t) const;
  void emit(double t, SampleKind kind);

  const LinearLagrangianSystem& sys_;
  SimulationOptions opt_;
  TimeSteppingOptions ts_;
  bool has_master_ = false, has_slave_ = false;
  const EventLog* ext_log_ = nullptr;
  SlaveOptions slave_options_;
  laws::ImpactLaw slave_law_;
  int f_ = 0, contacts_ = 0;  // degrees of freedom f, contacts (m in the paper)

  // State: (q, u) = the master, or the slave in a slave-only run; (e, v) = master - slave.
  Eigen::VectorXd q_, u_, e_, v_;
  double master_v_scale_ = 0.0, slave_v_scale_ = 0.0;

  std::optional<TrapezoidalStep> half_, half_last_;
  std::optional<MoreauJeanStep> mj_, mj_last_;

  // Work storage, sized once in the constructor: nothing below is resized in the step loop.
  Eigen::VectorXd f0_, fm_, f1_, F_, w_, wv_, ws_, us_, g_, r_, rd_, rd1_;
  Eigen::VectorXd gm_, gs_, gfm_, gfs_, Pm_, Ps_, dL_, du_, qlcp_;
  Eigen::MatrixXd Glcp_;
  std::vector<laws::LcpSolution> lcp_;  // one per active-set size: solveLcp never resizes
  laws::ImpactOutcome out_m_, out_s_;
  laws::ImpactWorkspace ws_m_, ws_s_;
  std::vector<laws::ContactSet> sets_;  // all 2^m sets (m <= kCachedSetContacts)
  laws::ContactSet dyn_set_;
  std::uint64_t dyn_mask_ = ~std::uint64_t{0};
  std::vector<int> index_;
  std::uint64_t prev_mask_ = 0;
  std::uint64_t slave_prev_mask_ = 0;  // the slave's closed set of the previous step
  // slave-only: log replay
  std::size_t log_cursor_ = 0;
  std::uint64_t log_closed_ = 0;
  // max_events_per_second: a ring buffer of the last event instants
  std::vector<double> ring_;
  std::size_t ring_head_ = 0, ring_count_ = 0;

  SimulationResult result_;
  RunHooks hooks_;
  Sample sample_;
  // Passes the new log entries to hooks_.on_event (the master's log as it grows; slave-only: the
  // given log up to log_cursor_).
  detail::EventPublisher events_;
  void publishEvents() {
    events_.publish(result_.log, has_master_ ? result_.log.size() : log_cursor_, hooks_.on_event);
  }
};

TimeStepper::TimeStepper(const LinearLagrangianSystem& system, const SimulationOptions& options,
                         const InitialState* master, const InitialState* slave, const EventLog* log,
                         const SlaveOptions& slave_options)
    : sys_(system),
      opt_(options),
      ts_(options.integrator.time_stepping),
      has_master_(master != nullptr),
      has_slave_(slave != nullptr),
      ext_log_(log),
      slave_options_(slave_options) {
  validateSimulationOptions(opt_);
  f_ = sys_.dofs();
  contacts_ = sys_.contacts();
  if (contacts_ > 64)
    throw std::invalid_argument("time stepping: at most 64 contacts are supported");
  auto checkState = [&](const InitialState& s, const std::string& who) {
    if (s.q0.size() != f_ || s.u0.size() != f_) {
      throw std::invalid_argument(who + ".q0/u0: expected " + std::to_string(f_) + " entries each");
    }
    if (!s.q0.allFinite() || !s.u0.allFinite())
      throw std::invalid_argument(who + ": non-finite initial state");
  };
  if (master != nullptr) checkState(*master, "master");
  if (slave != nullptr) checkState(*slave, "slave");
  if (!has_master_ && ext_log_ == nullptr)
    throw std::invalid_argument("simulation: a slave-only run needs an event log");
  slave_law_ = sys_.impactLaw();
  if (slave_options_.law) slave_law_.kind = *slave_options_.law;
  if (slave_options_.gating.kind != GatingKind::None)
    throw laws::InputError("slave_options.gating.kind",
                           "the time stepper has no gate (use the cvode or exact integrator)");

  result_.log = EventLog(contacts_);
  if (ext_log_ != nullptr) {
    if (ext_log_->contacts() != contacts_) {
      throw std::invalid_argument("event log: written for " + std::to_string(ext_log_->contacts()) +
                                  " contacts, the system has " + std::to_string(contacts_));
    }
    result_.log = *ext_log_;
  }
  const InitialState& first = has_master_ ? *master : *slave;
  q_ = first.q0;
  u_ = first.u0;
  if (joint()) {
    e_ = master->q0 - slave->q0;
    v_ = master->u0 - slave->u0;
  } else {
    e_.setZero(f_);
    v_.setZero(f_);
  }
  if (has_master_) master_v_scale_ = sys_.constraintVelocity(master->u0, 0.0).cwiseAbs().maxCoeff();
  if (has_slave_) slave_v_scale_ = sys_.constraintVelocity(slave->u0, 0.0).cwiseAbs().maxCoeff();

  for (Eigen::VectorXd* x : {&f0_, &fm_, &f1_, &F_, &w_, &wv_, &ws_, &us_, &du_}) x->setZero(f_);
  for (Eigen::VectorXd* x :
       {&g_, &r_, &rd_, &rd1_, &gm_, &gs_, &gfm_, &gfs_, &Pm_, &Ps_, &dL_, &qlcp_})
    x->setZero(contacts_);
  Glcp_.setZero(contacts_, contacts_);
  lcp_.resize(static_cast<std::size_t>(contacts_) + 1);
  for (int k = 0; k <= contacts_; ++k) {
    lcp_[static_cast<std::size_t>(k)].z.setZero(k);
    lcp_[static_cast<std::size_t>(k)].w.setZero(k);
  }
  // Sized as the laws size them, so that the first impact does not allocate either.
  const auto presize = [&](laws::ImpactOutcome& o, const laws::ImpactLaw& law) {
    const int n = law.kind == laws::ImpactLawKind::Poisson ? contacts_ : 0;
    o.Lambda.setZero(contacts_);
    o.gamma_plus.setZero(contacts_);
    o.Lambda_C.setZero(n);
    o.Lambda_E.setZero(n);
    o.gamma_C.setZero(n);
  };
  presize(out_m_, sys_.impactLaw());
  presize(out_s_, slave_law_);
  if (contacts_ <= kCachedSetContacts) {
    sets_.reserve(std::size_t{1} << contacts_);
    for (std::uint64_t mask = 0; mask < (std::uint64_t{1} << contacts_); ++mask) {
      std::vector<int> idx;
      for (int i = 0; i < contacts_; ++i) {
        if ((mask >> i) & 1U) idx.push_back(i);
      }
      sets_.emplace_back(std::move(idx));
    }
  }
  index_.reserve(static_cast<std::size_t>(contacts_));
  ring_.assign(static_cast<std::size_t>(opt_.max_events_per_second) + 1, 0.0);
  sample_.q_m.setZero(has_master_ ? f_ : 0);
  sample_.u_m.setZero(has_master_ ? f_ : 0);
}

void TimeStepper::buildSchemes(double h_last) {
  const double h = ts_.step;
  if (ts_.scheme == TimeSteppingScheme::VPreserving) {
    half_.emplace(sys_, 0.5 * h);
    if (h_last > 0.0) half_last_.emplace(sys_, 0.5 * h_last);
  } else {
    mj_.emplace(sys_, h, ts_.theta);
    if (h_last > 0.0) mj_last_.emplace(sys_, h_last, ts_.theta);
  }
}

const laws::ContactSet& TimeStepper::contactSet(std::uint64_t mask) {
  if (!sets_.empty()) return sets_[mask];
  if (mask != dyn_mask_) {  // m > kCachedSetContacts: allocates only when the set changes
    std::vector<int> idx;
    for (int i = 0; i < contacts_; ++i) {
      if ((mask >> i) & 1U) idx.push_back(i);
    }
    dyn_set_ = laws::ContactSet(std::move(idx));
    dyn_mask_ = mask;
  }
  return dyn_set_;
}

std::uint64_t TimeStepper::masterSet(const Eigen::VectorXd& q, double t) {
  // g(q, t) = W^T q + g_r + r(t) <= 0: the predicted closed set.
  sys_.gapOffset().value(t, r_);
  g_.noalias() = sys_.W().transpose() * q;
  std::uint64_t mask = 0;
  for (int i = 0; i < contacts_; ++i) {
    const double r = r_.size() == contacts_ ? r_(i) : 0.0;
    if (g_(i) + sys_.g_r()(i) + r <= 0.0) mask |= std::uint64_t{1} << i;
  }
  return mask;
}

std::uint64_t TimeStepper::logSet(double t1) {
  // Closed set of the step ending at t1 from the log: every contact with an impact,
  // accumulation or close entry in the step, or closed after the step's last entry.
  const auto& ev = result_.log.events();
  std::uint64_t touched = 0;
  while (log_cursor_ < ev.size() && ev[log_cursor_].t < t1) {
    const Event& e = ev[log_cursor_++];
    const std::uint64_t bit = std::uint64_t{1} << e.contact;
    switch (e.kind) {
      case EventKind::Close:
        log_closed_ |= bit;
        touched |= bit;
        break;
      case EventKind::Open:
        log_closed_ &= ~bit;
        break;
      case EventKind::Impact:
      case EventKind::Accumulation:
        touched |= bit;
        break;
    }
  }
  return touched | log_closed_;
}

void TimeStepper::countInstant(double t) {
  // Sliding one-second window over the instants with log entries (a run never hangs).
  const std::size_t cap = ring_.size();
  while (ring_count_ > 0 && ring_[ring_head_] < t - 1.0) {
    ring_head_ = (ring_head_ + 1) % cap;
    --ring_count_;
  }
  ring_[(ring_head_ + ring_count_) % cap] = t;
  ++ring_count_;
  if (static_cast<long>(ring_count_) > opt_.max_events_per_second) {
    std::ostringstream os;
    os.precision(17);
    os << "more than " << opt_.max_events_per_second
       << " events within one simulated second before t = " << t
       << " (max_events_per_second; time stepping logs at most one instant per step)";
    throw SimulationError(os.str());
  }
}

bool TimeStepper::logStep(double tau, std::uint64_t mask, const Eigen::VectorXd& impulse,
                          const Eigen::VectorXd& gamma_minus, const Eigen::VectorXd& gamma_plus) {
  const std::uint64_t changed = mask ^ prev_mask_;
  bool any = false;
  const double v_unit = master_v_scale_ > 0.0 ? master_v_scale_ : 1.0;
  double fastest = 0.0;
  for (int i = 0; i < contacts_; ++i) {
    const std::uint64_t bit = std::uint64_t{1} << i;
    if ((changed & bit) == 0) continue;
    any = true;
    if ((mask & bit) != 0) {
      result_.log.append({tau, i, EventKind::Close, gamma_minus(i), gamma_plus(i)});
      if (impulse(i) > 0.0 && gamma_minus(i) < -opt_.contact_velocity_tolerance * v_unit) {
        result_.log.append({tau, i, EventKind::Impact, gamma_minus(i), gamma_plus(i)});
        fastest = std::max(fastest, -gamma_minus(i));
      }
    } else {
      result_.log.append({tau, i, EventKind::Open, gamma_plus(i), gamma_plus(i)});
    }
  }
  master_v_scale_ = std::max(master_v_scale_, fastest);
  prev_mask_ = mask;
  return any;
}

void TimeStepper::slaveBookkeeping(std::uint64_t mask, const Eigen::VectorXd& impulse,
                                   const Eigen::VectorXd& gamma_minus,
                                   const Eigen::VectorXd& gamma_plus, double t) {
  const double scale = slave_v_scale_ > 0.0 ? slave_v_scale_ : 1.0;
  bool impact = false;
  double fastest = 0.0;
  // Counted like the master's impact entries: a contact entering the set with an impulse (the
  // law acting at every step of a persistent contact is not a new impact).
  const std::uint64_t entering = mask & ~slave_prev_mask_;
  for (int i = 0; i < contacts_; ++i) {
    if (((entering >> i) & 1U) == 0) continue;
    if (impulse(i) > 0.0 && gamma_minus(i) < -opt_.contact_velocity_tolerance * scale) {
      impact = true;
      fastest = std::max(fastest, -gamma_minus(i));
    }
  }
  if (!impact) return;
  ++result_.slave.impacts;
  slave_v_scale_ = std::max(slave_v_scale_, fastest);
  for (int i = 0; i < contacts_; ++i) {
    if (((mask >> i) & 1U) == 0) continue;
    if (gamma_plus(i) < -slave_options_.inadmissible_tolerance * slave_v_scale_) {
      if (result_.slave.inadmissible_impacts == 0) result_.slave.first_inadmissible_t = t;
      ++result_.slave.inadmissible_impacts;
      result_.slave.worst_inadmissible_gamma =
          std::min(result_.slave.worst_inadmissible_gamma, gamma_plus(i));
    }
  }
}

void TimeStepper::stepVPreserving(double t0, double h, const TrapezoidalStep& half) {
  const double tm = t0 + 0.5 * h;
  const double t1 = t0 + h;
  sys_.forcing().value(tm, fm_);
  sys_.forcing().value(t1, f1_);
  // First trapezoidal half step (the forcing by its trapezoidal average over [t0, tm]).
  F_ = f0_ + fm_;
  half.apply(q_, u_, &F_, w_);
  if (joint()) half.apply(e_, v_, nullptr, w_);

  const std::uint64_t mask = has_master_ ? masterSet(q_, tm) : logSet(t1);
  if (mask != 0 || (has_master_ && mask != prev_mask_)) {
    const laws::ContactSet& I = contactSet(mask);
    sys_.gapOffset().derivative(tm, rd_);
    const bool rheonomic = rd_.size() == contacts_;
    // Master: the system's law on I with gamma- = W^T u_mid + r'(t_mid).
    if (has_master_) {
      gm_.noalias() = sys_.W().transpose() * u_;
      if (rheonomic) gm_ += rd_;
      if (mask != 0) {
        laws::applyImpactLaw(sys_.impactLaw(), sys_.delassus(), gm_, I, out_m_, ws_m_, opt_.lcp);
      } else {
        out_m_.Lambda.setZero();
        out_m_.gamma_plus = gm_;
      }
    }
    // Slave: the same set I (chi), its own law and its own gamma-.
    if (has_slave_ && mask != 0) {
      if (joint()) {
        us_ = u_ - v_;
        gs_.noalias() = sys_.W().transpose() * us_;
      } else {
        gs_.noalias() = sys_.W().transpose() * u_;
      }
      if (rheonomic) gs_ += rd_;
      laws::applyImpactLaw(slave_law_, sys_.delassus(), gs_, I, out_s_, ws_s_, opt_.lcp);
    }
    const bool logged = has_master_ && mask != prev_mask_;
    if (logged) emit(tm, SampleKind::BeforeEvent);
    if (mask != 0) {
      if (has_master_) {
        du_.noalias() = sys_.massInverseW() * out_m_.Lambda;
        u_ += du_;
        if (joint()) {
          dL_ = out_m_.Lambda - out_s_.Lambda;
          du_.noalias() = sys_.massInverseW() * dL_;
          v_ += du_;  // M dv = W (Lambda_m - Lambda_s)
        }
      } else {
        du_.noalias() = sys_.massInverseW() * out_s_.Lambda;
        u_ += du_;
      }
      if (has_slave_) slaveBookkeeping(mask, out_s_.Lambda, gs_, out_s_.gamma_plus, tm);
    }
    if (logged) {
      logStep(tm, mask, out_m_.Lambda, gm_, out_m_.gamma_plus);
      countInstant(tm);
      emit(tm, SampleKind::AfterEvent);
    }
  }
  // Second trapezoidal half step.
  F_ = fm_ + f1_;
  half.apply(q_, u_, &F_, w_);
  if (joint()) half.apply(e_, v_, nullptr, w_);
  slave_prev_mask_ = mask;
  f0_.swap(f1_);  // f(t1) is the next step's f(t0) (swap: no copy, no allocation)
}

void TimeStepper::moreauJeanImpulse(const MoreauJeanStep& mj, std::uint64_t mask,
                                    const Eigen::VectorXd& restitution, const Eigen::VectorXd& gk,
                                    const Eigen::VectorXd& gfree, Eigen::VectorXd& P) {
  P.setZero();
  index_.clear();  // capacity m reserved: no allocation
  for (int i = 0; i < contacts_; ++i) {
    if ((mask >> i) & 1U) index_.push_back(i);
  }
  const auto k = static_cast<Eigen::Index>(index_.size());
  for (Eigen::Index a = 0; a < k; ++a) {
    const int ia = index_[static_cast<std::size_t>(a)];
    qlcp_(a) = gfree(ia) + restitution(ia) * gk(ia);
    for (Eigen::Index b = 0; b < k; ++b)
      Glcp_(a, b) = mj.Ghat(ia, index_[static_cast<std::size_t>(b)]);
  }
  laws::LcpSolution& sol = lcp_[static_cast<std::size_t>(k)];
  laws::solveLcp(Glcp_.topLeftCorner(k, k), qlcp_.head(k), sol, opt_.lcp);
  for (Eigen::Index a = 0; a < k; ++a) P(index_[static_cast<std::size_t>(a)]) = sol.z(a);
}

void TimeStepper::stepMoreauJean(double t0, double h, const MoreauJeanStep& mj) {
  const double th = mj.theta;
  const double t1 = t0 + h;
  const double tau = t0 + 0.5 * h;
  sys_.forcing().value(t1, f1_);
  F_ = (1.0 - th) * f0_ + th * f1_;
  mj.free(q_, u_, &F_, w_);
  if (joint()) mj.free(e_, v_, nullptr, wv_);

  std::uint64_t mask = 0;
  if (has_master_) {
    us_ = q_ + (h * (1.0 - th)) * u_;  // predicted position (us_ as scratch)
    mask = masterSet(us_, t0 + (1.0 - th) * h);
  } else {
    mask = logSet(t1);
  }
  if (mask != 0 || (has_master_ && mask != prev_mask_)) {
    sys_.gapOffset().derivative(t0, rd_);
    sys_.gapOffset().derivative(t1, rd1_);
    const bool rheonomic = rd_.size() == contacts_;
    auto gammas = [&](const Eigen::VectorXd& u0, const Eigen::VectorXd& ufree, Eigen::VectorXd& gk,
                      Eigen::VectorXd& gfree) {
      gk.noalias() = sys_.W().transpose() * u0;
      gfree.noalias() = sys_.W().transpose() * ufree;
      if (rheonomic) {
        gk += rd_;
        gfree += rd1_;
      }
    };
    Pm_.setZero();
    Ps_.setZero();
    if (has_master_) {
      gammas(u_, w_, gm_, gfm_);
      if (mask != 0) moreauJeanImpulse(mj, mask, sys_.impactLaw().restitution, gm_, gfm_, Pm_);
    }
    if (has_slave_ && mask != 0) {
      if (joint()) {
        us_ = u_ - v_;
        ws_ = w_ - wv_;
        gammas(us_, ws_, gs_, gfs_);
      } else {
        gammas(u_, w_, gs_, gfs_);
      }
      moreauJeanImpulse(mj, mask, slave_law_.restitution, gs_, gfs_, Ps_);
    }
    if (has_master_) {
      w_.noalias() += mj.B * Pm_;
      if (joint()) {
        dL_ = Pm_ - Ps_;
        wv_.noalias() += mj.B * dL_;
      }
    } else {
      w_.noalias() += mj.B * Ps_;
    }
    if (has_slave_ && mask != 0) {
      gfs_.noalias() += mj.Ghat * Ps_;  // gamma_s at t1
      slaveBookkeeping(mask, Ps_, gs_, gfs_, tau);
    }
    if (has_master_ && mask != prev_mask_) {
      gfm_.noalias() += mj.Ghat * Pm_;  // gamma_m at t1
      logStep(tau, mask, Pm_, gm_, gfm_);
      countInstant(tau);
    }
  }
  mj.finish(q_, u_, w_);
  if (joint()) mj.finish(e_, v_, wv_);
  slave_prev_mask_ = mask;
  f0_.swap(f1_);
}

void TimeStepper::checkFinite(double t) const {
  if (!q_.allFinite() || !u_.allFinite() || !e_.allFinite() || !v_.allFinite()) {
    std::ostringstream os;
    os.precision(17);
    os << "time stepping: non-finite state (NaN or Inf) at " << timeText(t) << " (step " << ts_.step
       << ")";
    throw SimulationError(os.str());
  }
}

void TimeStepper::emit(double t, SampleKind kind) {
  if (!hooks_.on_sample) return;
  sample_.t = t;
  sample_.kind = kind;
  if (has_master_) {
    sample_.q_m = q_;
    sample_.u_m = u_;
  }
  if (joint()) {
    sample_.q_s = q_ - e_;
    sample_.u_s = u_ - v_;
    sample_.e = e_;
    sample_.v = v_;
  } else if (has_slave_) {
    sample_.q_s = q_;
    sample_.u_s = u_;
  }
  hooks_.on_sample(sample_);
}

SimulationResult TimeStepper::run(double t_end, const RunHooks& hooks) {
  if (!std::isfinite(t_end) || !(t_end > 0.0))
    throw std::invalid_argument("t_end: must be finite and > 0");
  hooks_ = hooks;
  result_.t_end = t_end;
  const double h = ts_.step;
  // Steps: t_k = k h. If t_end is a multiple of h (to kStepMultipleTolerance) the last step
  // ends at t_end exactly; otherwise floor(t_end / h) full steps and one shorter last step.
  const double ratio = t_end / h;
  const double nearest = std::round(ratio);
  long full = 0;
  double h_last = 0.0;
  if (nearest >= 1.0 && std::abs(ratio - nearest) <= kStepMultipleTolerance * ratio) {
    full = static_cast<long>(nearest);
  } else {
    full = static_cast<long>(std::floor(ratio));
    h_last = t_end - static_cast<double>(full) * h;
  }
  buildSchemes(h_last);
  const long steps = full + (h_last > 0.0 ? 1 : 0);

  // Output instants (detail::OutputSchedule, as the event-driven engine's). Each is served by
  // the sample at the step time nearest to it (ties: the earlier step); a step serving several
  // is sampled once. Sample::t is the step time (the time of the state).
  detail::OutputSchedule schedule(t_end, opt_.dt_output, opt_.extra_output_times);
  // t_end itself is served only by the last step (a shorter last step may end within h/2).
  auto serve = [&](double t, double limit, bool final) {
    bool any = false;
    for (double target = schedule.next(); target <= limit && (final || !schedule.isEnd(target));
         target = schedule.next()) {
      any = true;
      schedule.advance();
      if (schedule.isEnd(target)) break;
    }
    if (any) {
      emit(t, SampleKind::Grid);
      if (hooks_.on_progress) hooks_.on_progress(t, result_.log.size());
    }
  };

  sys_.forcing().value(0.0, f0_);
  serve(0.0, 0.5 * std::min(h, t_end), false);
  // The step loop: every vector and matrix it touches was sized above (no allocation, except
  // the event log's amortized growth at logged instants).
  for (long k = 0; k < steps; ++k) {
    const double t0 = static_cast<double>(k) * h;
    const bool last = k + 1 == steps;
    const bool partial = last && h_last > 0.0;
    const double hk = partial ? h_last : (last ? t_end - t0 : h);
    if (ts_.scheme == TimeSteppingScheme::VPreserving) {
      // A last full step that ends at t_end up to round-off uses the step-h propagator.
      stepVPreserving(t0, hk, partial ? *half_last_ : *half_);
    } else {
      stepMoreauJean(t0, hk, partial ? *mj_last_ : *mj_);
    }
    const double t1 = last ? t_end : static_cast<double>(k + 1) * h;
    publishEvents();
    checkFinite(t1);
    serve(t1, last ? t_end : t1 + 0.5 * h, last);
  }
  result_.cvode.steps = steps;
  result_.final_state.t = t_end;
  if (has_master_) {
    result_.final_state.q_m = q_;
    result_.final_state.u_m = u_;
  }
  if (joint()) {
    result_.final_state.q_s = q_ - e_;
    result_.final_state.u_s = u_ - v_;
    result_.final_state.e = e_;
    result_.final_state.v = v_;
  } else if (has_slave_) {
    result_.final_state.q_s = q_;
    result_.final_state.u_s = u_;
  }
  return std::move(result_);
}

}  // namespace

SimulationResult timeStepMaster(const LinearLagrangianSystem& system, const InitialState& initial,
                                double t_end, const SimulationOptions& options,
                                const RunHooks& hooks) {
  TimeStepper stepper(system, options, &initial, nullptr, nullptr, {});
  return stepper.run(t_end, hooks);
}

SimulationResult timeStepObserver(const LinearLagrangianSystem& system, const InitialState& master,
                                  const InitialState& slave, double t_end,
                                  const SimulationOptions& options,
                                  const SlaveOptions& slave_options, const RunHooks& hooks) {
  TimeStepper stepper(system, options, &master, &slave, nullptr, slave_options);
  return stepper.run(t_end, hooks);
}

SimulationResult timeStepSlave(const LinearLagrangianSystem& system, const EventLog& log,
                               const InitialState& slave, double t_end,
                               const SimulationOptions& options, const SlaveOptions& slave_options,
                               const RunHooks& hooks) {
  TimeStepper stepper(system, options, nullptr, &slave, &log, slave_options);
  return stepper.run(t_end, hooks);
}

}  // namespace impactkit::core
