#include "engine/hybrid_engine.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <sstream>

#include "impactkit/core/engine/master_simulation.hpp"
#include "impactkit/core/integrators/time_stepping.hpp"
#include "impactkit/laws/errors.hpp"

namespace impactkit::core {

double automaticMaxStep(const LinearLagrangianSystem& system) {
  Eigen::GeneralizedSelfAdjointEigenSolver<Eigen::MatrixXd> es(system.K(), system.M(),
                                                               Eigen::EigenvaluesOnly);
  double omega = std::sqrt(std::max(es.eigenvalues().maxCoeff(), 0.0));
  omega = std::max({omega, system.forcing().maxFrequency(), system.gapOffset().maxFrequency()});
  if (!(omega > 0.0)) return 0.0;  // no time scale: leave CVODE unbounded
  return 2.0 * std::numbers::pi / omega / 8.0;
}

namespace detail {

namespace {

/// CVODE gets the phase's constant Jacobian (cvodeJacobian) from this many degrees of freedom on;
/// below, its own difference quotients as before. The difference quotients cost 2f right-hand
/// sides of O(f^2) per Jacobian against O(f^2) per step, so they matter only for large f (a few
/// per cent of the CPU at f = 10, ~20 % at f = 100, the dominant cost at f = 500:
/// docs/benchmarks.md). The two Jacobians agree to round-off (the right-hand side is affine),
/// but CVODE's Newton iterates, and so its results, differ at the tolerance level: below the
/// threshold every run stays bit-identical to the difference-quotient runs.
constexpr int kConstantJacobianMinDofs = 30;

laws::ContactSet setOf(const std::vector<bool>& mask) {
  return laws::ContactSet::fromMask(mask);
}

}  // namespace

HybridEngine::HybridEngine(const LinearLagrangianSystem& system, const SimulationOptions& options,
                           EngineSetup setup)
    : sys_(system), opt_(options), setup_(std::move(setup)) {
  validateSimulationOptions(opt_);
  f_ = sys_.dofs();
  contacts_ = sys_.contacts();
  has_master_ = setup_.master.has_value();
  has_slave_ = setup_.slave.has_value();
  replay_ = setup_.track != nullptr;
  if (replay_ && !(has_master_ && has_slave_))
    throw std::invalid_argument("simulation: a replayed master needs master and slave");
  if (!has_master_ && !has_slave_) throw std::invalid_argument("simulation: nothing to simulate");
  if (!has_master_ && setup_.external_log == nullptr) {
    throw std::invalid_argument("simulation: a slave-only run needs an event log");
  }
  auto checkState = [&](const InitialState& s, const std::string& who) {
    if (s.q0.size() != f_ || s.u0.size() != f_) {
      throw std::invalid_argument(who + ".q0/u0: expected " + std::to_string(f_) + " entries each");
    }
    if (!s.q0.allFinite() || !s.u0.allFinite())
      throw std::invalid_argument(who + ": non-finite initial state");
  };
  if (has_master_) checkState(*setup_.master, "master");
  if (has_slave_) checkState(*setup_.slave, "slave");
  if (opt_.integrator.max_step == 0.0) opt_.integrator.max_step = automaticMaxStep(sys_);

  slave_law_ = sys_.impactLaw();
  validateGating(setup_.slave_options.gating, sys_);
  gated_ = has_slave_ && setup_.slave_options.gating.kind == GatingKind::Window;
  if (gated_) {
    // c_i = W_i^T K^-1 W_i (K positive definite: validateGating), by a factorization of K.
    const Eigen::MatrixXd KiW = Eigen::LLT<Eigen::MatrixXd>(sys_.K()).solve(sys_.W());
    gate_c_ = (sys_.W().transpose() * KiW).diagonal();
  }
  if (setup_.slave_options.law) slave_law_.kind = *setup_.slave_options.law;

  master_roots_ = has_master_ ? 2 * contacts_ : 0;
  slave_root0_ = master_roots_;
  nroots_ = master_roots_ + (has_slave_ ? contacts_ : 0);
  const GatingOptions& gating = setup_.slave_options.gating;
  if (gated_ && (gating.move || gating.fill)) {
    if (has_master_) {
      throw laws::InputError(
          gating.move ? "slave_options.gating.move" : "slave_options.gating.fill",
          "moved times and filled-in misses act on a measured log only (a "
          "slave-only run: observe --events)");
    }
    gap_roots_ = true;
    gap_root0_ = nroots_;
    nroots_ += contacts_;
    consumed_.assign(setup_.external_log->size(), false);
    const auto m = static_cast<std::size_t>(contacts_);
    pending_deadline_.assign(m, std::numeric_limits<double>::quiet_NaN());
    pending_measured_.assign(m, std::numeric_limits<double>::quiet_NaN());
    last_applied_.assign(m, -std::numeric_limits<double>::infinity());
    gate_window_now_.setZero(contacts_);
  }
  const int n = joint() ? 4 * f_ : 2 * f_;
  y_.setZero(n);
  if (has_master_) {
    y_.head(f_) = setup_.master->q0;
    y_.segment(f_, f_) = setup_.master->u0;
    if (has_slave_) {
      y_.segment(2 * f_, f_) = setup_.master->q0 - setup_.slave->q0;
      y_.segment(3 * f_, f_) = setup_.master->u0 - setup_.slave->u0;
    }
    master_v_scale_ = sys_.constraintVelocity(setup_.master->u0, setup_.t0).cwiseAbs().maxCoeff();
  } else {
    y_.head(f_) = setup_.slave->q0;
    y_.segment(f_, f_) = setup_.slave->u0;
  }
  if (has_slave_) {
    slave_v_scale_ = sys_.constraintVelocity(setup_.slave->u0, 0.0).cwiseAbs().maxCoeff();
  }
  master_stuck_.assign(static_cast<std::size_t>(contacts_), false);
  slave_clutch_.assign(static_cast<std::size_t>(contacts_), false);
  slave_stuck_.assign(static_cast<std::size_t>(contacts_), false);
  sequences_ = ImpactSequenceTracker(contacts_);
  F_.setZero(f_);
  root_work_.setZero(nroots_);
  a_m_.setZero(f_);
  lambda_m_.setZero(contacts_);
  q_s_.setZero(f_);
  u_s_.setZero(f_);
  a_s_.setZero(f_);
  lambda_s_.setZero(contacts_);
  r0_.setZero(contacts_);
  r1_.setZero(contacts_);
  dl_.setZero(contacts_);
  fv_.setZero(f_);
  ev_.setZero(f_);
  master_forces_.reset(sys_, {});
  slave_forces_.reset(sys_, {});
  result_.log = setup_.external_log != nullptr ? *setup_.external_log : EventLog(contacts_);
  if (result_.log.contacts() != contacts_) {
    throw std::invalid_argument("event log: written for " + std::to_string(result_.log.contacts()) +
                                " contacts, the system has " + std::to_string(contacts_));
  }

  if (opt_.integrator.kind == IntegratorKind::TimeStep) {
    // The time stepper is a different algorithm, not a smooth-phase integrator of this engine.
    throw std::invalid_argument("integrator: 'timestep' is not an event-driven integrator");
  }
  if (opt_.integrator.kind == IntegratorKind::Exact) {
    tail_flow_.emplace(sys_, laws::ContactSet{});
    auto exact = std::make_unique<ExactSmoothIntegrator>(
        n, nroots_, [this](double t, Eigen::Ref<Eigen::VectorXd> tail) {
          const Eigen::VectorXd z =
              tail_flow_->augment(Eigen::VectorXd::Zero(f_), Eigen::VectorXd::Zero(f_), t);
          tail = z.tail(tail.size());
        });
    exact_ = exact.get();
    integ_ = std::move(exact);
  } else {
    integ_ = std::make_unique<CvodeSmoothIntegrator>(CvodeIntegrator(
        n, nroots_, opt_.integrator,
        [this](double t, const Eigen::Ref<const Eigen::VectorXd>& y,
               Eigen::Ref<Eigen::VectorXd> yd) { rhs(t, y, yd); },
        [this](double t, const Eigen::Ref<const Eigen::VectorXd>& y,
               Eigen::Ref<Eigen::VectorXd> r) { roots(t, y, r); }));
  }
}

std::string HybridEngine::at() const {
  std::ostringstream os;
  os.precision(17);
  os << "t = " << t_;
  return os.str();
}

void HybridEngine::slaveState(const Eigen::Ref<const Eigen::VectorXd>& y, Eigen::VectorXd& q_s,
                              Eigen::VectorXd& u_s) const {
  if (joint()) {
    q_s.noalias() = y.head(f_) - y.segment(2 * f_, f_);
    u_s.noalias() = y.segment(f_, f_) - y.segment(3 * f_, f_);
  } else {
    q_s = y.head(f_);
    u_s = y.segment(f_, f_);
  }
}

void HybridEngine::changeMasterPosition(const Eigen::VectorXd& dq) {
  y_.head(f_) += dq;
  if (joint()) y_.segment(2 * f_, f_) += dq;  // the slave does not move: e = q_m - q_s moves
  result_.max_position_projection =
      std::max(result_.max_position_projection, dq.cwiseAbs().maxCoeff());
}

void HybridEngine::changeMasterVelocity(const Eigen::VectorXd& du) {
  y_.segment(f_, f_) += du;
  if (joint()) y_.segment(3 * f_, f_) += du;
}

void HybridEngine::changeSlaveVelocity(const Eigen::VectorXd& du) {
  if (joint()) {
    y_.segment(3 * f_, f_) -= du;
  } else {
    y_.segment(f_, f_) += du;
  }
}

// ---------------------------------------------------------------------------------------------
// Smooth phase

void HybridEngine::evaluate(double t, const Eigen::Ref<const Eigen::VectorXd>& y) {
  if (has_master_ || has_slave_) sys_.forcing().value(t, fv_);
  if (has_master_) {
    const auto q = y.head(f_);
    const auto u = y.segment(f_, f_);
    F_ = fv_;
    F_.noalias() -= sys_.C() * u;
    F_.noalias() -= sys_.K() * q;
    a_m_ = F_;
    sys_.massFactor().solveInPlace(a_m_);
    master_forces_.apply(t, a_m_, lambda_m_);
  }
  if (has_slave_) {
    slaveState(y, q_s_, u_s_);
    F_ = fv_;
    F_.noalias() -= sys_.C() * u_s_;
    F_.noalias() -= sys_.K() * q_s_;
    a_s_ = F_;
    sys_.massFactor().solveInPlace(a_s_);
    slave_forces_.apply(t, a_s_, lambda_s_);
  }
}

void HybridEngine::rhs(double t, const Eigen::Ref<const Eigen::VectorXd>& y,
                       Eigen::Ref<Eigen::VectorXd> ydot) {
  evaluate(t, y);
  if (has_master_) {
    ydot.head(f_) = y.segment(f_, f_);
    ydot.segment(f_, f_) = a_m_;
    if (joint()) {
      // Error dynamics M v' + C v + K e = W (lambda_m - lambda_s): the forcing cancels exactly.
      const auto e = y.segment(2 * f_, f_);
      const auto v = y.segment(3 * f_, f_);
      dl_ = lambda_m_ - lambda_s_;
      ev_.noalias() = sys_.W() * dl_;
      ev_.noalias() -= sys_.C() * v;
      ev_.noalias() -= sys_.K() * e;
      sys_.massFactor().solveInPlace(ev_);
      ydot.segment(2 * f_, f_) = v;
      ydot.segment(3 * f_, f_) = ev_;
    }
  } else {
    ydot.head(f_) = u_s_;
    ydot.segment(f_, f_) = a_s_;
  }
}

void HybridEngine::roots(double t, const Eigen::Ref<const Eigen::VectorXd>& y,
                         Eigen::Ref<Eigen::VectorXd> r) {
  evaluate(t, y);
  sys_.gapOffset().derivative(t, r1_);
  if (replay_) {
    r.head(master_roots_).setOnes();  // the master's events come from its track
  } else if (has_master_) {
    const auto q = y.head(f_);
    const auto u = y.segment(f_, f_);
    sys_.gapOffset().value(t, r0_);
    for (int i = 0; i < contacts_; ++i) {
      if (master_stuck_[static_cast<std::size_t>(i)]) {
        r(2 * i) = lambda_m_(i);
        r(2 * i + 1) = 1.0;
      } else {
        r(2 * i) = sys_.W().col(i).dot(q) + sys_.g_r()(i) + r0_(i) + opt_.root_offset;
        r(2 * i + 1) = opt_.grazing_guard ? sys_.W().col(i).dot(u) + r1_(i) : 1.0;
      }
    }
  }
  if (has_slave_) {
    for (int i = 0; i < contacts_; ++i) {
      const auto ii = static_cast<std::size_t>(i);
      double value = 1.0;
      if (slave_stuck_[ii]) {
        value = lambda_s_(i);
      } else if (slave_clutch_[ii]) {
        value = sys_.W().col(i).dot(u_s_) + r1_(i) + slave_root_offset_;
      }
      r(slave_root0_ + i) = value;
    }
  }
  if (gap_roots_) {
    sys_.gapOffset().value(t, r0_);
    for (int i = 0; i < contacts_; ++i) {
      const bool on = gate_sync_ && !slave_clutch_[static_cast<std::size_t>(i)];
      r(gap_root0_ + i) = on ? sys_.W().col(i).dot(q_s_) + sys_.g_r()(i) + r0_(i) : 1.0;
    }
  }
}

bool HybridEngine::anyRootExactlyZero() {
  roots(t_, y_, root_work_);
  return (root_work_.array() == 0.0).any();
}

const HybridEngine::ExactPhaseModel& HybridEngine::exactPhase() {
  std::vector<bool> key = master_stuck_;
  key.insert(key.end(), slave_stuck_.begin(), slave_stuck_.end());
  key.insert(key.end(), slave_clutch_.begin(), slave_clutch_.end());
  key.push_back(gate_sync_);
  if (const auto it = exact_modes_.find(key); it != exact_modes_.end()) return it->second;

  // Master and slave modes over their own z = (x, h), x = (q, u): x' = A_xx x + A_xh h,
  // h' = A_hh h (the harmonics are the same for both).
  std::optional<ModeFlow> master_flow, slave_flow;
  if (has_master_) master_flow.emplace(sys_, setOf(master_stuck_));
  if (has_slave_) slave_flow.emplace(sys_, setOf(slave_stuck_));
  const ModeFlow& any = master_flow ? *master_flow : *slave_flow;
  const int x = 2 * f_;
  const int n = static_cast<int>(y_.size());
  const int nh = any.augmentedSize() - x;
  const int N = n + nh;
  const int one = n;  // the constant state in Z
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(N, N);
  A.bottomRightCorner(nh, nh) = any.generator().bottomRightCorner(nh, nh);
  auto xx = [&](const ModeFlow& fl) { return fl.generator().topLeftCorner(x, x); };
  auto xh = [&](const ModeFlow& fl) { return fl.generator().topRightCorner(x, nh); };
  const ModeFlow& first = has_master_ ? *master_flow : *slave_flow;
  A.topLeftCorner(x, x) = xx(first);
  A.block(0, n, x, nh) = xh(first);
  if (joint()) {
    // y = (x_m, x_m - x_s): (x_m - x_s)' = (A_m - A_s) x_m + A_s (x_m - x_s) + (b_m - b_s) h.
    // Equal modes make the x_m block exactly zero, so the error state sees no round-off of x_m.
    A.block(x, 0, x, x) = xx(*master_flow) - xx(*slave_flow);
    A.block(x, x, x, x) = xx(*slave_flow);
    A.block(x, n, x, nh) = xh(*master_flow) - xh(*slave_flow);
  }

  // A row over a mode's z = (x, h) as a row over Z; `slave_of_joint`: x_s = x_m - (e, v).
  Eigen::MatrixXd R = Eigen::MatrixXd::Zero(nroots_, N);
  auto put = [&](int r, const Eigen::Ref<const Eigen::RowVectorXd>& row, bool slave_of_joint) {
    R.row(r).head(x) = row.head(x);
    if (slave_of_joint) R.row(r).segment(x, x) = -row.head(x);
    R.row(r).tail(nh) = row.tail(nh);
  };
  auto indexIn = [](const laws::ContactSet& set, int i) {
    for (int k = 0; k < set.size(); ++k) {
      if (set[k] == i) return k;
    }
    throw std::logic_error("exact integrator: contact missing from its stuck set");
  };
  for (int i = 0; replay_ && i < contacts_; ++i) {
    R(2 * i, one) = 1.0;
    R(2 * i + 1, one) = 1.0;
  }
  for (int i = 0; has_master_ && !replay_ && i < contacts_; ++i) {
    if (master_stuck_[static_cast<std::size_t>(i)]) {
      put(2 * i, master_flow->forceRows().row(indexIn(master_flow->stuck(), i)), false);
      R(2 * i + 1, one) = 1.0;
    } else {
      put(2 * i, master_flow->gapRows().row(i), false);
      R(2 * i, one) += opt_.root_offset;
      if (opt_.grazing_guard) {
        put(2 * i + 1, master_flow->velocityRows().row(i), false);
      } else {
        R(2 * i + 1, one) = 1.0;
      }
    }
  }
  for (int i = 0; has_slave_ && i < contacts_; ++i) {
    const auto ii = static_cast<std::size_t>(i);
    const int r = slave_root0_ + i;
    if (slave_stuck_[ii]) {
      put(r, slave_flow->forceRows().row(indexIn(slave_flow->stuck(), i)), joint());
    } else if (slave_clutch_[ii]) {
      put(r, slave_flow->velocityRows().row(i), joint());  // + slave_root_offset_ per phase
    } else {
      R(r, one) = 1.0;
    }
  }
  for (int i = 0; gap_roots_ && i < contacts_; ++i) {
    const int r = gap_root0_ + i;
    if (gate_sync_ && !slave_clutch_[static_cast<std::size_t>(i)]) {
      put(r, slave_flow->gapRows().row(i), false);
    } else {
      R(r, one) = 1.0;
    }
  }
  // A (hence the mode) depends on the stuck sets alone; the clutches change root rows only.
  std::vector<bool> flow_key = master_stuck_;
  flow_key.insert(flow_key.end(), slave_stuck_.begin(), slave_stuck_.end());
  auto flow = exact_flows_.find(flow_key);
  if (flow == exact_flows_.end()) {
    flow =
        exact_flows_
            .emplace(std::move(flow_key), LinearMode::make(std::move(A), opt_.integrator.max_step))
            .first;
  }
  ExactPhaseModel model{&flow->second, std::move(R)};
  return exact_modes_.emplace(std::move(key), std::move(model)).first->second;
}

Eigen::MatrixXd HybridEngine::runJacobian(const std::vector<bool>& stuck) {
  if (minv_kc_.size() == 0) {
    Eigen::MatrixXd kc(f_, 2 * f_);
    kc.leftCols(f_) = -sys_.K();
    kc.rightCols(f_) = -sys_.C();
    minv_kc_ = sys_.massFactor().solve(kc);
  }
  Eigen::MatrixXd J = Eigen::MatrixXd::Zero(2 * f_, 2 * f_);
  J.block(0, f_, f_, f_).setIdentity();
  J.bottomRows(f_) = minv_kc_;
  const laws::ContactSet S = setOf(stuck);
  if (!S.empty()) {
    // a -= M^-1 W_S G_SS^-1 W_S^T a, column by column of the linear part (StuckContactForces).
    Eigen::MatrixXd W_S(f_, S.size()), MinvW_S(f_, S.size());
    for (int k = 0; k < S.size(); ++k) {
      W_S.col(k) = sys_.W().col(S[k]);
      MinvW_S.col(k) = sys_.massInverseW().col(S[k]);
    }
    const Eigen::LLT<Eigen::MatrixXd> G_SS(sys_.delassusBlock(S));
    const Eigen::MatrixXd b = G_SS.solve(W_S.transpose() * minv_kc_);
    J.bottomRows(f_).noalias() -= MinvW_S * b;
  }
  return J;
}

const Eigen::MatrixXd& HybridEngine::cvodeJacobian() {
  std::vector<bool> key = master_stuck_;
  key.insert(key.end(), slave_stuck_.begin(), slave_stuck_.end());
  if (const auto it = cvode_jacobians_.find(key); it != cvode_jacobians_.end()) return it->second;
  const int x = 2 * f_;
  Eigen::MatrixXd J;
  if (joint()) {
    const Eigen::MatrixXd J_m = runJacobian(master_stuck_);
    const Eigen::MatrixXd J_s = runJacobian(slave_stuck_);
    J = Eigen::MatrixXd::Zero(2 * x, 2 * x);
    J.topLeftCorner(x, x) = J_m;
    J.bottomLeftCorner(x, x) = J_m - J_s;
    J.bottomRightCorner(x, x) = J_s;
  } else {
    J = runJacobian(has_master_ ? master_stuck_ : slave_stuck_);
  }
  return cvode_jacobians_.emplace(std::move(key), std::move(J)).first->second;
}

void HybridEngine::startPhase() {
  master_forces_.reset(sys_, setOf(master_stuck_));
  slave_forces_.reset(sys_, setOf(slave_stuck_));
  const double s_scale = slave_v_scale_ > 0.0 ? slave_v_scale_ : 1.0;
  slave_root_offset_ = 0.01 * opt_.contact_velocity_tolerance * s_scale;
  if (exact_ != nullptr) {
    const ExactPhaseModel& model = exactPhase();
    Eigen::MatrixXd R = model.roots;
    const auto one = static_cast<Eigen::Index>(y_.size());
    for (int i = 0; has_slave_ && i < contacts_; ++i) {
      const auto ii = static_cast<std::size_t>(i);
      if (slave_clutch_[ii] && !slave_stuck_[ii]) R(slave_root0_ + i, one) += slave_root_offset_;
    }
    exact_->setPhase(*model.mode, std::move(R));
  } else if (f_ >= kConstantJacobianMinDofs) {
    integ_->setJacobian(&cvodeJacobian());
  }
  integ_->reinit(t_, y_);
  phase_start_ = t_;
  std::vector<int> dirs(static_cast<std::size_t>(nroots_), -1);
  for (int i = 0; i < master_roots_ / 2; ++i) {
    dirs[static_cast<std::size_t>(2 * i + 1)] = master_stuck_[static_cast<std::size_t>(i)] ? 0 : +1;
  }  // gap roots of the slave (gap_roots_): -1, the gap coming down through 0
  integ_->setRootDirections(dirs);
  if (!has_master_) {
    // Slave-only: stop exactly at the next logged event.
    const auto& ev = result_.log.events();
    if (log_cursor_ < ev.size()) integ_->setStopTime(ev[log_cursor_].t);
  }
}

// ---------------------------------------------------------------------------------------------
// Events: counting and output (their resolution is in event_resolution.cpp)

void HybridEngine::countEvent() {
  recent_events_.push_back(t_);
  while (!recent_events_.empty() && recent_events_.front() < t_ - 1.0) recent_events_.pop_front();
  if (static_cast<int>(recent_events_.size()) > opt_.max_events_per_second) {
    std::ostringstream os;
    os.precision(17);
    os << "more than " << opt_.max_events_per_second
       << " events within one simulated second before t = " << t_
       << " (max_events_per_second; an accumulation the Zeno cut-off does not resolve?)";
    throw SimulationError(os.str());
  }
}

void HybridEngine::publishEvents() {
  if (replay_) return;  // the master's engine publishes its own events
  events_.publish(result_.log, has_master_ ? result_.log.size() : log_cursor_, hooks_.on_event);
}

void HybridEngine::emit(SampleKind kind) {
  if (replay_) {
    // Grid samples pair with the master's; the slave's own event instants (clutch stick and
    // release) have no master sample and are not sampled (replayInstant samples the master's).
    if (kind != SampleKind::Grid) return;
    auto& samples = setup_.track->samples;
    const auto it = std::find_if(samples.begin(), samples.end(),
                                 [](const MasterSample& m) { return m.kind == SampleKind::Grid; });
    if (it == samples.end() || std::abs(it->t - t_) > 1e-9 * (1.0 + std::abs(t_)))
      throw std::logic_error("observer: no master sample at the output instant " + at());
    const MasterSample m = std::move(*it);
    samples.erase(it);
    emitReplay(m);
    return;
  }
  if (!hooks_.on_sample) return;
  sample_.t = t_;
  sample_.kind = kind;
  if (has_master_) {
    sample_.q_m = y_.head(f_);
    sample_.u_m = y_.segment(f_, f_);
  }
  if (has_slave_) slaveState(y_, sample_.q_s, sample_.u_s);
  if (joint()) {
    sample_.e = y_.segment(2 * f_, f_);
    sample_.v = y_.segment(3 * f_, f_);
  }
  hooks_.on_sample(sample_);
}

// ---------------------------------------------------------------------------------------------
// Replay of a recorded master (observer)

void HybridEngine::emitReplay(const MasterSample& m) {
  if (!hooks_.on_sample) return;
  sample_.t = m.t;
  sample_.kind = m.kind;
  sample_.q_m = m.q;
  sample_.u_m = m.u;
  sample_.e = y_.segment(2 * f_, f_);
  sample_.v = y_.segment(3 * f_, f_);
  sample_.q_s = m.q - sample_.e;
  sample_.u_s = m.u - sample_.v;
  hooks_.on_sample(sample_);
}

void HybridEngine::replayStart() {
  // The master at t = 0 after its own start (projections, impacts, closes at t = 0): its copy
  // takes that state, and the error state the same change (the slave does not move).
  MasterTrack& track = *setup_.track;
  if (track.samples.empty() || track.samples.front().kind != SampleKind::Grid)
    throw std::logic_error("observer: the master's track does not start with its t = 0 sample");
  const MasterSample& m0 = track.samples.front();
  y_.segment(2 * f_, f_) += m0.q - y_.head(f_);
  y_.segment(3 * f_, f_) += m0.u - y_.segment(f_, f_);
  y_.head(f_) = m0.q;
  y_.segment(f_, f_) = m0.u;
  const auto& ev = eventLog().events();
  std::size_t k = 0;
  for (; k < ev.size() && ev[k].t <= 0.0; ++k) {
    if (ev[k].kind == EventKind::Close)
      master_stuck_[static_cast<std::size_t>(ev[k].contact)] = true;
    if (ev[k].kind == EventKind::Open)
      master_stuck_[static_cast<std::size_t>(ev[k].contact)] = false;
  }
  applyLogEntries(0, k, {});
  log_cursor_ = k;
}

void HybridEngine::replayStopTime(double target) {
  // The master runs ahead of the replay by more than one step of the replay's integrator, so
  // that its next event instant is known before the replay's integrator could step past it.
  MasterTrack& track = *setup_.track;
  const double lookahead = 2.0 * std::max(opt_.integrator.max_step, opt_.dt_output);
  if (!track.finished && track.t_known < target + lookahead) track.extend(target + lookahead);
  if (track.failure && target > track.t_known && t_ >= track.t_known)
    std::rethrow_exception(track.failure);
  for (const MasterSample& m : track.samples) {
    if (m.kind == SampleKind::BeforeEvent) {
      integ_->setStopTime(m.t);
      return;
    }
  }
  // No master event known yet: never integrate past the known master.
  if (!track.finished || track.failure) integ_->setStopTime(track.t_known);
}

void HybridEngine::replayInstant() {
  auto& samples = setup_.track->samples;
  const auto first = std::find_if(samples.begin(), samples.end(),
                                  [](const MasterSample& m) { return m.kind != SampleKind::Grid; });
  if (first == samples.end() || first->t != t_) return;  // the end of the known master: go on
  // Every master event of this instant (one or more Before/After pairs at the same t).
  auto last = first;
  while (std::next(last) != samples.end() && std::next(last)->t == t_ &&
         std::next(last)->kind != SampleKind::Grid)
    ++last;
  if (first->kind != SampleKind::BeforeEvent || last->kind != SampleKind::AfterEvent) {
    // The master failed while resolving this instant: its sample before the instant, as in
    // simulateMaster's output, and its failure.
    if (setup_.track->failure) {
      if (first->kind == SampleKind::BeforeEvent) emitReplay(*first);
      std::rethrow_exception(setup_.track->failure);
    }
    throw std::logic_error("observer: incomplete master event at " + at());
  }
  const MasterSample before = *first;
  const MasterSample after = *last;
  samples.erase(first, std::next(last));
  emitReplay(before);
  // The master's jump moves the error state by the same amount (the slave does not move), and
  // the master's copy is reset to the master, so that its integration error does not build up.
  y_.segment(2 * f_, f_) += after.q - before.q;
  y_.segment(3 * f_, f_) += after.u - before.u;
  y_.head(f_) = after.q;
  y_.segment(f_, f_) = after.u;
  const auto& ev = eventLog().events();
  std::size_t k = log_cursor_;
  for (; k < ev.size() && ev[k].t <= t_; ++k) {
    if (ev[k].kind == EventKind::Close)
      master_stuck_[static_cast<std::size_t>(ev[k].contact)] = true;
    if (ev[k].kind == EventKind::Open)
      master_stuck_[static_cast<std::size_t>(ev[k].contact)] = false;
  }
  applyLogEntries(log_cursor_, k, {});
  log_cursor_ = k;
  countEvent();
  emitReplay(after);
  startPhase();
}

// ---------------------------------------------------------------------------------------------
// The run

SimulationResult HybridEngine::run(double t_end, const RunHooks& hooks) {
  begin(t_end, hooks);
  while (step()) {
  }
  return finish();
}

void HybridEngine::progress() {
  if (hooks_.on_progress) hooks_.on_progress(t_, eventLog().size());
}

void HybridEngine::begin(double t_end, const RunHooks& hooks) {
  if (!std::isfinite(t_end) || !(t_end > 0.0))
    throw std::invalid_argument("t_end: must be finite and > 0");
  if (setup_.t0 != 0.0) throw std::logic_error("engine: a run from t0 != 0 has no schedule");
  result_.t_end = t_end;
  schedule_ = OutputSchedule(t_end, opt_.dt_output, opt_.extra_output_times);
  start(hooks);
  emit(SampleKind::Grid);  // the schedule's first instant, t = 0
  progress();
  schedule_.advance();
}

void HybridEngine::beginUnscheduled(const RunHooks& hooks) {
  if (!std::isfinite(setup_.t0)) throw std::invalid_argument("t0: must be finite");
  if (replay_ || !has_master_ || has_slave_)
    throw std::logic_error("engine: an unscheduled run is a master-only run");
  start(hooks);
}

bool HybridEngine::advanceToward(double target) {
  if (!(target >= t_)) throw std::logic_error("engine: advanceToward into the past");
  if (target == t_) return true;
  double tret = t_;
  const auto status = integ_->advance(target, tret, y_);
  if (status == CvodeIntegrator::Status::ReachedOutput) {
    t_ = target;
    notifyFlowed();
    return true;
  }
  if (status != CvodeIntegrator::Status::Root)
    throw std::logic_error("engine: unexpected stop of a master-only run");
  t_ = tret;
  if (handleRoots()) {
    startPhase();
    return false;
  }
  if (exact_ == nullptr && t_ > phase_start_ && anyRootExactlyZero()) startPhase();
  return t_ >= target;
}

void HybridEngine::start(const RunHooks& hooks) {
  hooks_ = hooks;
  integ_->setStopFlag(hooks.stop);
  t_ = setup_.t0;
  const auto& ev = result_.log.events();
  if (replay_) {
    replayStart();
  } else if (has_master_) {
    resolveMaster({}, {});
    if (has_slave_) applyLogEntries(0, result_.log.size(), {});
  } else {
    if (!ev.empty() && ev.front().t < 0.0) {
      throw std::invalid_argument("event log: events before t = 0");
    }
    std::size_t k = 0;
    while (k < ev.size() && ev[k].t <= 0.0) ++k;
    if (k > 0) applyLogEntries(0, k, {});
    log_cursor_ = k;
  }
  publishEvents();
  startPhase();
}

bool HybridEngine::step() {
  const double target = schedule_.next();
  if (target - t_ <= 1e-13 * (1.0 + std::abs(t_))) {
    // The output instant coincides with an event instant: the state there is the right limit.
    const double keep = t_;
    t_ = target;
    emit(SampleKind::Grid);
    t_ = keep;
    progress();
    if (schedule_.isEnd(target)) return false;
    schedule_.advance();
    return true;
  }
  if (replay_) replayStopTime(target);
  double tret = t_;
  const auto status = integ_->advance(target, tret, y_);
  if (status == CvodeIntegrator::Status::ReachedOutput) {
    t_ = target;
    notifyFlowed();
    emit(SampleKind::Grid);
    progress();
    if (schedule_.isEnd(target)) return false;
    schedule_.advance();
  } else if (status == CvodeIntegrator::Status::Root) {
    t_ = tret;
    if (handleRoots()) {
      startPhase();
    } else if (exact_ == nullptr && t_ > phase_start_ && anyRootExactlyZero()) {
      // A root without an event (e.g. the guard gamma_i of a contact just released with
      // lambda_i -> 0, which stays at round-off zero): CVODE stops with CV_ILL_INPUT
      // ("root found at and very near t") when a root function is exactly zero at the root
      // and just after it. A restart deactivates such a root until it leaves zero (CVODE
      // only: the exact integrator has no such rule; at most one restart per instant).
      startPhase();
    }
  } else if (replay_) {  // StopTime: a master event instant, or the end of the known master
    t_ = tret;
    replayInstant();
  } else {  // StopTime: the next logged event (slave-only runs)
    const auto& ev = result_.log.events();
    t_ = ev[log_cursor_].t;
    std::size_t k = log_cursor_;
    while (k < ev.size() && ev[k].t == t_) ++k;
    emit(SampleKind::BeforeEvent);
    applyLogEntries(log_cursor_, k, {});
    log_cursor_ = k;
    publishEvents();
    countEvent();
    emit(SampleKind::AfterEvent);
    startPhase();
  }
  return true;
}

SimulationResult HybridEngine::finish() {
  result_.cvode = integ_->statistics();
  result_.final_state.t = t_;
  if (has_master_) {
    result_.final_state.q_m = y_.head(f_);
    result_.final_state.u_m = y_.segment(f_, f_);
  }
  if (has_slave_) slaveState(y_, result_.final_state.q_s, result_.final_state.u_s);
  if (joint()) {
    result_.final_state.e = y_.segment(2 * f_, f_);
    result_.final_state.v = y_.segment(3 * f_, f_);
  }
  return std::move(result_);
}

}  // namespace detail

SimulationResult simulateMaster(const LinearLagrangianSystem& system, const InitialState& initial,
                                double t_end, const SimulationOptions& options,
                                const RunHooks& hooks) {
  if (options.integrator.kind == IntegratorKind::TimeStep)
    return timeStepMaster(system, initial, t_end, options, hooks);
  detail::EngineSetup setup;
  setup.master = initial;
  detail::HybridEngine engine(system, options, std::move(setup));
  return engine.run(t_end, hooks);
}

SimulationResult simulateObserver(const LinearLagrangianSystem& system, const InitialState& master,
                                  const InitialState& slave, double t_end,
                                  const SimulationOptions& options,
                                  const SlaveOptions& slave_options, const RunHooks& hooks) {
  if (options.integrator.kind == IntegratorKind::TimeStep)
    return timeStepObserver(system, master, slave, t_end, options, slave_options, hooks);
  // The master runs alone, exactly as simulateMaster runs it (same engine, same calls), a little
  // ahead of the slave; the replay engine integrates the slave's error state (e, v) against the
  // master's recorded modes, jumps and samples. Nothing flows back into the master.
  detail::EngineSetup master_setup;
  master_setup.master = master;
  detail::HybridEngine master_engine(system, options, std::move(master_setup));
  detail::MasterTrack track;
  track.log = &master_engine.eventLog();
  RunHooks master_hooks;
  master_hooks.on_event = hooks.on_event;
  master_hooks.stop = hooks.stop;
  master_hooks.on_sample = [&track](const Sample& s) {
    track.samples.push_back({s.t, s.kind, s.q_m, s.u_m});
    track.t_known = s.t;
  };
  track.extend = [&](double t) {
    while (!track.finished && track.t_known < t) {
      try {
        track.finished = !master_engine.step();
      } catch (...) {
        track.failure = std::current_exception();
        track.finished = true;
      }
    }
  };
  master_engine.begin(t_end, master_hooks);

  detail::EngineSetup setup;
  setup.master = master;
  setup.slave = slave;
  setup.track = &track;
  setup.slave_options = slave_options;
  detail::HybridEngine engine(system, options, std::move(setup));
  RunHooks replay_hooks = hooks;
  replay_hooks.on_event = nullptr;
  SimulationResult result = engine.run(t_end, replay_hooks);
  track.extend(std::numeric_limits<double>::infinity());
  SimulationResult m = master_engine.finish();
  result.log = std::move(m.log);
  result.accumulations = std::move(m.accumulations);
  result.max_position_projection = m.max_position_projection;
  result.max_velocity_projection = m.max_velocity_projection;
  result.grazing_recoveries = m.grazing_recoveries;
  result.cvode.steps += m.cvode.steps;
  result.cvode.rhs_evaluations += m.cvode.rhs_evaluations;
  result.cvode.root_evaluations += m.cvode.root_evaluations;
  result.cvode.jacobian_evaluations += m.cvode.jacobian_evaluations;
  result.cvode.reinitialisations += m.cvode.reinitialisations;
  Sample& fs = result.final_state;
  fs.q_m = m.final_state.q_m;
  fs.u_m = m.final_state.u_m;
  fs.q_s = fs.q_m - fs.e;
  fs.u_s = fs.u_m - fs.v;
  return result;
}

SimulationResult simulateSlave(const LinearLagrangianSystem& system, const EventLog& log,
                               const InitialState& slave, double t_end,
                               const SimulationOptions& options, const SlaveOptions& slave_options,
                               const RunHooks& hooks) {
  if (options.integrator.kind == IntegratorKind::TimeStep)
    return timeStepSlave(system, log, slave, t_end, options, slave_options, hooks);
  detail::EngineSetup setup;
  setup.slave = slave;
  setup.external_log = &log;
  setup.slave_options = slave_options;
  detail::HybridEngine engine(system, options, std::move(setup));
  return engine.run(t_end, hooks);
}

}  // namespace impactkit::core
