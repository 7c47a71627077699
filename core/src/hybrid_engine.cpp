#include "hybrid_engine.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <sstream>

#include "impactkit/core/master_simulation.hpp"
#include "impactkit/core/time_stepping.hpp"
#include "impactkit/laws/impact_map.hpp"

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

laws::ContactSet setOf(const std::vector<bool>& mask) {
  return laws::ContactSet::fromMask(mask);
}

}  // namespace

HybridEngine::HybridEngine(const LinearLagrangianSystem& system, const SimulationOptions& options,
                           EngineSetup setup)
    : sys_(system), opt_(options), setup_(std::move(setup)) {
  validateSimulationOptions(opt_);
  f_ = sys_.dofs();
  m_ = sys_.contacts();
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
  if (setup_.slave_options.law) slave_law_.kind = *setup_.slave_options.law;

  master_roots_ = has_master_ ? 2 * m_ : 0;
  slave_root0_ = master_roots_;
  nroots_ = master_roots_ + (has_slave_ ? m_ : 0);
  const int n = joint() ? 4 * f_ : 2 * f_;
  y_.setZero(n);
  if (has_master_) {
    y_.head(f_) = setup_.master->q0;
    y_.segment(f_, f_) = setup_.master->u0;
    if (has_slave_) {
      y_.segment(2 * f_, f_) = setup_.master->q0 - setup_.slave->q0;
      y_.segment(3 * f_, f_) = setup_.master->u0 - setup_.slave->u0;
    }
    v_scale_ = sys_.constraintVelocity(setup_.master->u0, 0.0).cwiseAbs().maxCoeff();
  } else {
    y_.head(f_) = setup_.slave->q0;
    y_.segment(f_, f_) = setup_.slave->u0;
  }
  if (has_slave_) {
    s_v_scale_ = sys_.constraintVelocity(setup_.slave->u0, 0.0).cwiseAbs().maxCoeff();
  }
  m_stuck_.assign(static_cast<std::size_t>(m_), false);
  s_clutch_.assign(static_cast<std::size_t>(m_), false);
  s_stuck_.assign(static_cast<std::size_t>(m_), false);
  sequences_ = ImpactSequenceTracker(m_);
  F_.setZero(f_);
  root_work_.setZero(nroots_);
  a_m_.setZero(f_);
  lambda_m_.setZero(m_);
  q_s_.setZero(f_);
  u_s_.setZero(f_);
  a_s_.setZero(f_);
  lambda_s_.setZero(m_);
  r0_.setZero(m_);
  r1_.setZero(m_);
  dl_.setZero(m_);
  fv_.setZero(f_);
  ev_.setZero(f_);
  m_forces_.reset(sys_, {});
  s_forces_.reset(sys_, {});
  result_.log = setup_.external_log != nullptr ? *setup_.external_log : EventLog(m_);
  if (result_.log.contacts() != m_) {
    throw std::invalid_argument("event log: written for " + std::to_string(result_.log.contacts()) +
                                " contacts, the system has " + std::to_string(m_));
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

Eigen::VectorXd HybridEngine::freeAcceleration(const Eigen::VectorXd& q,
                                               const Eigen::VectorXd& u) const {
  Eigen::VectorXd F = sys_.forcing().value(t_) - sys_.C() * u - sys_.K() * q;
  return sys_.massFactor().solve(F);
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
    m_forces_.apply(t, a_m_, lambda_m_);
  }
  if (has_slave_) {
    slaveState(y, q_s_, u_s_);
    F_ = fv_;
    F_.noalias() -= sys_.C() * u_s_;
    F_.noalias() -= sys_.K() * q_s_;
    a_s_ = F_;
    sys_.massFactor().solveInPlace(a_s_);
    s_forces_.apply(t, a_s_, lambda_s_);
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
    for (int i = 0; i < m_; ++i) {
      if (m_stuck_[static_cast<std::size_t>(i)]) {
        r(2 * i) = lambda_m_(i);
        r(2 * i + 1) = 1.0;
      } else {
        r(2 * i) = sys_.W().col(i).dot(q) + sys_.g_r()(i) + r0_(i) + opt_.root_offset;
        r(2 * i + 1) = opt_.grazing_guard ? sys_.W().col(i).dot(u) + r1_(i) : 1.0;
      }
    }
  }
  if (has_slave_) {
    for (int i = 0; i < m_; ++i) {
      const auto ii = static_cast<std::size_t>(i);
      double value = 1.0;
      if (s_stuck_[ii]) {
        value = lambda_s_(i);
      } else if (s_clutch_[ii]) {
        value = sys_.W().col(i).dot(u_s_) + r1_(i) + s_root_offset_;
      }
      r(slave_root0_ + i) = value;
    }
  }
}

bool HybridEngine::anyRootExactlyZero() {
  roots(t_, y_, root_work_);
  return (root_work_.array() == 0.0).any();
}

const HybridEngine::ExactPhaseModel& HybridEngine::exactPhase() {
  std::vector<bool> key = m_stuck_;
  key.insert(key.end(), s_stuck_.begin(), s_stuck_.end());
  key.insert(key.end(), s_clutch_.begin(), s_clutch_.end());
  if (const auto it = exact_modes_.find(key); it != exact_modes_.end()) return it->second;

  // Master and slave modes over their own z = (x, h), x = (q, u): x' = A_xx x + A_xh h,
  // h' = A_hh h (the harmonics are the same for both).
  std::optional<ModeFlow> master_flow, slave_flow;
  if (has_master_) master_flow.emplace(sys_, setOf(m_stuck_));
  if (has_slave_) slave_flow.emplace(sys_, setOf(s_stuck_));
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
  for (int i = 0; replay_ && i < m_; ++i) {
    R(2 * i, one) = 1.0;
    R(2 * i + 1, one) = 1.0;
  }
  for (int i = 0; has_master_ && !replay_ && i < m_; ++i) {
    if (m_stuck_[static_cast<std::size_t>(i)]) {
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
  for (int i = 0; has_slave_ && i < m_; ++i) {
    const auto ii = static_cast<std::size_t>(i);
    const int r = slave_root0_ + i;
    if (s_stuck_[ii]) {
      put(r, slave_flow->forceRows().row(indexIn(slave_flow->stuck(), i)), joint());
    } else if (s_clutch_[ii]) {
      put(r, slave_flow->velocityRows().row(i), joint());  // + s_root_offset_ per phase
    } else {
      R(r, one) = 1.0;
    }
  }
  ExactPhaseModel model{LinearMode::make(std::move(A), opt_.integrator.max_step), std::move(R)};
  return exact_modes_.emplace(std::move(key), std::move(model)).first->second;
}

void HybridEngine::startPhase() {
  m_forces_.reset(sys_, setOf(m_stuck_));
  s_forces_.reset(sys_, setOf(s_stuck_));
  const double s_scale = s_v_scale_ > 0.0 ? s_v_scale_ : 1.0;
  s_root_offset_ = 0.01 * opt_.contact_velocity_tolerance * s_scale;
  if (exact_ != nullptr) {
    const ExactPhaseModel& model = exactPhase();
    Eigen::MatrixXd R = model.roots;
    const auto one = static_cast<Eigen::Index>(y_.size());
    for (int i = 0; has_slave_ && i < m_; ++i) {
      const auto ii = static_cast<std::size_t>(i);
      if (s_clutch_[ii] && !s_stuck_[ii]) R(slave_root0_ + i, one) += s_root_offset_;
    }
    exact_->setPhase(model.mode, std::move(R));
  }
  integ_->reinit(t_, y_);
  phase_start_ = t_;
  std::vector<int> dirs(static_cast<std::size_t>(nroots_), -1);
  for (int i = 0; i < master_roots_ / 2; ++i) {
    dirs[static_cast<std::size_t>(2 * i + 1)] = m_stuck_[static_cast<std::size_t>(i)] ? 0 : +1;
  }
  integ_->setRootDirections(dirs);
  if (!has_master_) {
    // Slave-only: stop exactly at the next logged event.
    const auto& ev = result_.log.events();
    if (log_cursor_ < ev.size()) integ_->setStopTime(ev[log_cursor_].t);
  }
}

// ---------------------------------------------------------------------------------------------
// Events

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

void HybridEngine::refineGapCrossing(const std::vector<int>& contacts) {
  // CVODE located the zero of g_i + root_offset; the impact belongs where g_i = 0, which is
  // root_offset / |gamma_i| earlier (1e-7 s for a slow impact of 1e-5 m/s at the default
  // offset). Bisection on CVODE's interpolant over [max(t_n - h_u, phase start), t]; the exact
  // integrator bisects each gap's closed form itself (the root row is g_i + root_offset).
  if (exact_ != nullptr) {
    double first = std::numeric_limits<double>::infinity();
    for (int i : contacts) {
      const double tc = exact_->levelCrossing(2 * i, opt_.root_offset);
      if (tc < first) first = tc;  // NaN (no crossing: round-off) never wins
    }
    if (std::isfinite(first) && first < t_) {
      t_ = first;
      integ_->dky(t_, 0, y_);
    }
    return;
  }
  Eigen::VectorXd yy(y_.size());
  auto g = [&](double tt) {
    integ_->dky(tt, 0, yy);
    const Eigen::VectorXd gap = sys_.gap(yy.head(f_), tt);
    double lowest = std::numeric_limits<double>::infinity();
    for (int i : contacts) lowest = std::min(lowest, gap(i));
    return lowest;  // the first of the contacts to reach zero decides
  };
  double lo = std::max(integ_->internalTime() - integ_->lastStepSize(), phase_start_);
  double hi = t_;
  if (!(lo < hi) || g(lo) < 0.0 || g(hi) > 0.0) return;  // nothing to refine (round-off)
  for (int it = 0;
       it < 200 && hi - lo > 2.0 * std::numeric_limits<double>::epsilon() * (1.0 + std::abs(hi));
       ++it) {
    const double mid = 0.5 * (lo + hi);
    (g(mid) > 0.0 ? lo : hi) = mid;
  }
  t_ = hi;
  integ_->dky(t_, 0, y_);
}

bool HybridEngine::handleRoots() {
  const auto& rf = integ_->rootsFound();
  std::vector<int> gap_roots, lambda_roots, slave_hits, slave_released;
  bool recovered = false;
  if (has_master_ && !replay_) {
    // Guard: a gamma_i root (a minimum of g_i) with g_i below zero means the gap dipped below
    // zero and came back within one step, so CVODE saw no sign change of g_i: find the
    // crossing by bisection on CVODE's interpolant over the last step.
    double t_cross = std::numeric_limits<double>::infinity();
    int i_cross = -1;
    Eigen::VectorXd yy(y_.size());
    for (int i = 0; i < m_; ++i) {
      if (m_stuck_[static_cast<std::size_t>(i)] || rf[static_cast<std::size_t>(2 * i + 1)] == 0)
        continue;
      auto h = [&](double tt) {
        integ_->dky(tt, 0, yy);
        return sys_.gap(yy.head(f_), tt)(i) + opt_.root_offset;
      };
      if (h(t_) >= 0.0) continue;
      double lo = std::max(integ_->internalTime() - integ_->lastStepSize(), phase_start_);
      double hi = t_;
      if (h(lo) < 0.0) {
        throw SimulationError("contact " + std::to_string(i) + ": penetration found at " + at() +
                              " that began before the last step (lower max_step)");
      }
      for (int it = 0; it < 200 && hi - lo > 4.0 * std::numeric_limits<double>::epsilon() *
                                                 (1.0 + std::abs(hi));
           ++it) {
        const double mid = 0.5 * (lo + hi);
        (h(mid) >= 0.0 ? lo : hi) = mid;
      }
      if (hi < t_cross) {
        t_cross = hi;
        i_cross = i;
      }
    }
    if (i_cross >= 0) {
      ++result_.grazing_recoveries;
      recovered = true;
      t_ = t_cross;
      integ_->dky(t_, 0, y_);
      gap_roots.push_back(i_cross);
    } else {
      for (int i = 0; i < m_; ++i) {
        if (rf[static_cast<std::size_t>(2 * i)] == 0) continue;
        (m_stuck_[static_cast<std::size_t>(i)] ? lambda_roots : gap_roots).push_back(i);
      }
      if (!gap_roots.empty()) refineGapCrossing(gap_roots);
    }
  }
  // Slave roots belong to the returned instant; after a grazing recovery the state went back
  // to an earlier crossing, and they are found again after the restart.
  if (has_slave_ && !recovered) {
    for (int i = 0; i < m_; ++i) {
      if (rf[static_cast<std::size_t>(slave_root0_ + i)] == 0) continue;
      if (s_stuck_[static_cast<std::size_t>(i)]) {
        slave_released.push_back(i);
      } else if (s_clutch_[static_cast<std::size_t>(i)]) {
        slave_hits.push_back(i);
      }
    }
  }
  if (gap_roots.empty() && lambda_roots.empty() && slave_hits.empty() && slave_released.empty()) {
    return false;
  }
  emit(SampleKind::BeforeEvent);
  if (!gap_roots.empty() || !lambda_roots.empty()) {
    const std::size_t before = result_.log.size();
    resolveMaster(gap_roots, lambda_roots);
    if (has_slave_) applyLogEntries(before, result_.log.size(), slave_released);
    publishEvents();
  } else {
    resolveSlaveClutches(slave_released);
  }
  countEvent();
  emit(SampleKind::AfterEvent);
  return true;
}

void HybridEngine::resolveMaster(const std::vector<int>& gap_roots,
                                 const std::vector<int>& lambda_roots) {
  Eigen::VectorXd q = y_.head(f_);
  Eigen::VectorXd u = y_.segment(f_, f_);
  const Eigen::VectorXd g = sys_.gap(q, t_);
  Eigen::VectorXd gamma = sys_.constraintVelocity(u, t_);
  auto isIn = [](const std::vector<int>& v, int i) {
    return std::find(v.begin(), v.end(), i) != v.end();
  };

  std::vector<int> J, I;
  for (int i = 0; i < m_; ++i) {
    const bool stuck = m_stuck_[static_cast<std::size_t>(i)];
    if (stuck || isIn(gap_roots, i) || g(i) <= opt_.gap_tolerance) J.push_back(i);
  }
  if (J.empty()) return;
  const double v_unit = v_scale_ > 0.0 ? v_scale_ : 1.0;
  for (int i : J) {
    if (!m_stuck_[static_cast<std::size_t>(i)] &&
        gamma(i) < -opt_.contact_velocity_tolerance * v_unit) {
      I.push_back(i);
    }
  }
  const laws::ContactSet Jset(J);
  if (!I.empty()) {
    double fastest = 0.0;
    for (int i : I) fastest = std::max(fastest, -gamma(i));
    if (v_scale_ == 0.0) v_scale_ = fastest;
    std::vector<int> cut;
    for (int i : I) {
      if (-gamma(i) < opt_.zeno_velocity_tolerance * v_scale_) cut.push_back(i);
    }
    v_scale_ = std::max(v_scale_, fastest);
    const laws::ImpactOutcome full =
        laws::applyImpactLaw(sys_.impactLaw(), sys_.delassus(), gamma, Jset, opt_.lcp);
    {
      // A rebound too small to follow also ends the sequence: with the constraint acceleration
      // a_i < 0 after the impact, contact i flies back to g_i = 0 within 2 gamma_i+ / |a_i|, and
      // its apex gamma_i+^2 / (2 |a_i|) lies inside the closed band g_i <= gap_tolerance. The
      // root search cannot resolve such a flight (with a small restitution its apex is of the
      // order of the root offset, and CVODE's interpolant may put the gap below zero while
      // gamma_i > 0, after which the contact's root never fires again): the sequence on i is
      // cut here as at the Zeno threshold.
      Eigen::VectorXd r2;
      sys_.gapOffset().secondDerivative(t_, r2);
      const Eigen::VectorXd a =
          sys_.W().transpose() * freeAcceleration(q, u + sys_.massInverseW() * full.Lambda) + r2;
      for (int i : I) {
        const double gp = full.gamma_plus(i);
        if (a(i) < 0.0 && gp * gp <= 2.0 * opt_.gap_tolerance * -a(i) &&
            std::find(cut.begin(), cut.end(), i) == cut.end())
          cut.push_back(i);
      }
      std::sort(cut.begin(), cut.end());
    }
    laws::ImpactLaw law = sys_.impactLaw();
    for (int i : cut) law.restitution(i) = 0.0;
    laws::ImpactOutcome cut_outcome;  // solved only if some contact is cut
    if (!cut.empty())
      cut_outcome = laws::applyImpactLaw(law, sys_.delassus(), gamma, Jset, opt_.lcp);
    const laws::ImpactOutcome& out = cut.empty() ? full : cut_outcome;
    const Eigen::VectorXd du = sys_.massInverseW() * out.Lambda;
    double discarded = 0.0;
    if (!cut.empty()) {
      // Constraint-space kinetic energy 1/2 gamma^T G^-1 gamma: the energy of the motion
      // relative to the (possibly moving, r(t)) constraints, which the rest of the sequence
      // would have dissipated.
      discarded = laws::constraintKineticEnergy(sys_.delassusFactor(), full.gamma_plus) -
                  laws::constraintKineticEnergy(sys_.delassusFactor(), out.gamma_plus);
    }
    changeMasterVelocity(du);
    u += du;
    for (int i : I) {
      sequences_.recordImpact(i, t_, -gamma(i));
      result_.log.append({t_, i, EventKind::Impact, gamma(i), out.gamma_plus(i)});
    }
    bool first_cut = true;
    for (int i : cut) {
      AccumulationRecord rec;
      rec.t_cut = t_;
      rec.t_limit = std::max(t_, sequences_.extrapolatedLimit(i));
      rec.contact = i;
      rec.impacts = sequences_.length(i);
      rec.gamma_minus = gamma(i);
      rec.discarded_energy = first_cut ? discarded : 0.0;  // one cut impact, one energy
      first_cut = false;
      result_.accumulations.push_back(rec);
      result_.log.append({t_, i, EventKind::Accumulation, gamma(i), out.gamma_plus(i)});
      sequences_.reset(i);
    }
    // Impacting contacts are at g = 0 (up to the root offset): put them there exactly.
    std::vector<int> on_surface = I;
    for (int i = 0; i < m_; ++i) {
      if (m_stuck_[static_cast<std::size_t>(i)]) on_surface.push_back(i);
    }
    std::sort(on_surface.begin(), on_surface.end());
    const Eigen::VectorXd dq = projectPositions(sys_, laws::ContactSet(on_surface), t_, q);
    changeMasterPosition(dq);
    gamma = sys_.constraintVelocity(u, t_);
  }
  // Candidates for persistent contact: closed contacts with gamma = 0 (stuck ones, and those an
  // impact left at rest), except the ones whose contact force just reached zero.
  std::vector<int> P;
  for (int i : J) {
    if (isIn(lambda_roots, i)) continue;
    if (m_stuck_[static_cast<std::size_t>(i)] ||
        std::abs(gamma(i)) <= opt_.contact_velocity_tolerance * v_unit) {
      P.push_back(i);
    }
  }
  std::vector<bool> stuck(static_cast<std::size_t>(m_), false);
  const laws::ContactSet Pset(P);
  if (!P.empty()) {
    const Eigen::VectorXd dq = projectPositions(sys_, Pset, t_, q);
    changeMasterPosition(dq);
    const Eigen::VectorXd du = projectVelocities(sys_, Pset, t_, u);
    changeMasterVelocity(du);
    result_.max_velocity_projection =
        std::max(result_.max_velocity_projection, du.cwiseAbs().maxCoeff());
    const ContactForceDecision d = decideClosedContacts(sys_, Pset, freeAcceleration(q, u), t_,
                                                        opt_.force_tolerance, opt_.lcp);
    for (int i : d.stuck) stuck[static_cast<std::size_t>(i)] = true;
  }
  // Contacts released at their lambda root: g = 0 and gamma = 0 exactly at the opening.
  if (!lambda_roots.empty()) {
    std::vector<int> opened = lambda_roots;
    for (int i = 0; i < m_; ++i) {
      if (stuck[static_cast<std::size_t>(i)]) opened.push_back(i);
    }
    std::sort(opened.begin(), opened.end());
    opened.erase(std::unique(opened.begin(), opened.end()), opened.end());
    const laws::ContactSet O(opened);
    changeMasterPosition(projectPositions(sys_, O, t_, q));
    changeMasterVelocity(projectVelocities(sys_, O, t_, u));
  }
  gamma = sys_.constraintVelocity(u, t_);
  for (int i = 0; i < m_; ++i) {
    const auto ii = static_cast<std::size_t>(i);
    if (m_stuck_[ii] && !stuck[ii])
      result_.log.append({t_, i, EventKind::Open, gamma(i), gamma(i)});
    if (!m_stuck_[ii] && stuck[ii]) {
      result_.log.append({t_, i, EventKind::Close, gamma(i), gamma(i)});
      sequences_.reset(i);
    }
  }
  m_stuck_ = stuck;
}

void HybridEngine::applyLogEntries(std::size_t first, std::size_t last,
                                   const std::vector<int>& released) {
  const auto& ev = eventLog().events();
  std::vector<bool> chi = s_clutch_;  // chi_i(t) = 1 on closed intervals ...
  bool impact = false;
  std::vector<int> closes;
  // The master replaced the unresolved rest of an accumulating impact sequence by one
  // completely inelastic impact (the Zeno cut): the slave's impacts of that sequence are
  // replaced the same way, so that a synchronised slave stays synchronised through the cut.
  laws::ImpactLaw law = slave_law_;
  for (std::size_t k = first; k < last; ++k) {
    const auto c = static_cast<std::size_t>(ev[k].contact);
    chi[c] = true;  // ... and at every instant with an event of contact i (g_i = 0)
    if (ev[k].kind == EventKind::Impact) impact = true;
    if (ev[k].kind == EventKind::Close) closes.push_back(ev[k].contact);
    if (ev[k].kind == EventKind::Accumulation) law.restitution(ev[k].contact) = 0.0;
  }
  slaveState(y_, q_s_, u_s_);
  const Eigen::VectorXd gamma_s = sys_.constraintVelocity(u_s_, t_);
  for (int i : closes) {
    if (gamma_s(i) < 0.0) impact = true;  // gamma_s,i < 0 when chi_i switches on: impact now
  }
  const laws::ContactSet Js = laws::ContactSet::fromMask(chi);
  if (impact && !Js.empty()) {
    double fastest = 0.0;
    for (int j : Js) fastest = std::max(fastest, std::abs(gamma_s(j)));
    s_v_scale_ = std::max(s_v_scale_, fastest);
    const laws::ImpactOutcome out =
        laws::applyImpactLaw(law, sys_.delassus(), gamma_s, Js, opt_.lcp);
    changeSlaveVelocity(sys_.massInverseW() * out.Lambda);
    ++result_.slave.impacts;
    const double scale = s_v_scale_ > 0.0 ? s_v_scale_ : 1.0;
    for (int j : Js) {
      if (out.gamma_plus(j) < -setup_.slave_options.inadmissible_tolerance * scale) {
        if (result_.slave.inadmissible_impacts == 0) result_.slave.first_inadmissible_t = t_;
        ++result_.slave.inadmissible_impacts;
        result_.slave.worst_inadmissible_gamma =
            std::min(result_.slave.worst_inadmissible_gamma, out.gamma_plus(j));
      }
    }
  }
  for (std::size_t k = first; k < last; ++k) {
    const auto c = static_cast<std::size_t>(ev[k].contact);
    if (ev[k].kind == EventKind::Close) s_clutch_[c] = true;
    if (ev[k].kind == EventKind::Open) {
      s_clutch_[c] = false;
      s_stuck_[c] = false;
    }
  }
  resolveSlaveClutches(released);
}

void HybridEngine::resolveSlaveClutches(const std::vector<int>& released) {
  slaveState(y_, q_s_, u_s_);
  Eigen::VectorXd q_s = q_s_;
  Eigen::VectorXd u_s = u_s_;
  const Eigen::VectorXd gamma_s = sys_.constraintVelocity(u_s, t_);
  const double scale = s_v_scale_ > 0.0 ? s_v_scale_ : 1.0;
  std::vector<int> P;
  for (int i = 0; i < m_; ++i) {
    const auto ii = static_cast<std::size_t>(i);
    if (!s_clutch_[ii]) continue;
    if (std::find(released.begin(), released.end(), i) != released.end()) continue;
    if (s_stuck_[ii] || std::abs(gamma_s(i)) <= opt_.contact_velocity_tolerance * scale)
      P.push_back(i);
  }
  std::vector<bool> stuck(static_cast<std::size_t>(m_), false);
  if (!P.empty()) {
    const laws::ContactSet Pset(P);
    const Eigen::VectorXd du = projectVelocities(sys_, Pset, t_, u_s);
    changeSlaveVelocity(du);
    const ContactForceDecision d = decideClosedContacts(sys_, Pset, freeAcceleration(q_s, u_s), t_,
                                                        opt_.force_tolerance, opt_.lcp);
    for (int i : d.stuck) {
      const auto ii = static_cast<std::size_t>(i);
      stuck[ii] = true;
      if (!s_stuck_[ii]) ++result_.slave.clutch_sticks;
    }
  }
  // A released clutch starts with gamma_s,i = 0 exactly.
  if (!released.empty()) {
    std::vector<int> R;
    for (int i : released) {
      if (s_clutch_[static_cast<std::size_t>(i)]) R.push_back(i);
    }
    for (int i = 0; i < m_; ++i) {
      if (stuck[static_cast<std::size_t>(i)]) R.push_back(i);
    }
    std::sort(R.begin(), R.end());
    R.erase(std::unique(R.begin(), R.end()), R.end());
    if (!R.empty()) changeSlaveVelocity(projectVelocities(sys_, laws::ContactSet(R), t_, u_s));
  }
  s_stuck_ = stuck;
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
    if (ev[k].kind == EventKind::Close) m_stuck_[static_cast<std::size_t>(ev[k].contact)] = true;
    if (ev[k].kind == EventKind::Open) m_stuck_[static_cast<std::size_t>(ev[k].contact)] = false;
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
  const auto first = std::find_if(samples.begin(), samples.end(), [](const MasterSample& m) {
    return m.kind != SampleKind::Grid;
  });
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
    if (ev[k].kind == EventKind::Close) m_stuck_[static_cast<std::size_t>(ev[k].contact)] = true;
    if (ev[k].kind == EventKind::Open) m_stuck_[static_cast<std::size_t>(ev[k].contact)] = false;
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
  hooks_ = hooks;
  result_.t_end = t_end;
  schedule_ = OutputSchedule(t_end, opt_.dt_output, opt_.extra_output_times);
  t_ = 0.0;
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
  emit(SampleKind::Grid);  // the schedule's first instant, t = 0
  progress();
  schedule_.advance();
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
