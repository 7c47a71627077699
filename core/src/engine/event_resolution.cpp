// Event resolution of the event-driven engine (HybridEngine, hybrid_engine.hpp): what happens
// at an instant where the smooth phase stops. handleRoots reads the roots the integrator found
// (with the grazing guard's recovery of a gap that dipped below zero within one step),
// refineGapCrossing moves a gap root back from g_i + root_offset = 0 to g_i = 0, resolveMaster
// applies the impact law, the Zeno cut and the contact-force decision to the master (eqs. 8-9,
// 12-14), and applyLogEntries / resolveSlaveClutches do the slave's part from the event log
// (chi(t)). The smooth phase, the replay and the run loop are in hybrid_engine.cpp.

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <string>

#include "engine/hybrid_engine.hpp"
#include "impactkit/laws/impact_map.hpp"

namespace impactkit::core::detail {

Eigen::VectorXd HybridEngine::freeAcceleration(const Eigen::VectorXd& q,
                                               const Eigen::VectorXd& u) const {
  Eigen::VectorXd F = sys_.forcing().value(t_) - sys_.C() * u - sys_.K() * q;
  return sys_.massFactor().solve(F);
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
    for (int i = 0; i < contacts_; ++i) {
      if (master_stuck_[static_cast<std::size_t>(i)] ||
          rf[static_cast<std::size_t>(2 * i + 1)] == 0)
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
      for (int i = 0; i < contacts_; ++i) {
        if (rf[static_cast<std::size_t>(2 * i)] == 0) continue;
        (master_stuck_[static_cast<std::size_t>(i)] ? lambda_roots : gap_roots).push_back(i);
      }
      if (!gap_roots.empty()) refineGapCrossing(gap_roots);
    }
  }
  // Slave roots belong to the returned instant; after a grazing recovery the state went back
  // to an earlier crossing, and they are found again after the restart.
  if (has_slave_ && !recovered) {
    for (int i = 0; i < contacts_; ++i) {
      if (rf[static_cast<std::size_t>(slave_root0_ + i)] == 0) continue;
      if (slave_stuck_[static_cast<std::size_t>(i)]) {
        slave_released.push_back(i);
      } else if (slave_clutch_[static_cast<std::size_t>(i)]) {
        slave_hits.push_back(i);
      }
    }
  }
  std::vector<int> crossings;  // the slave's own gap crossings (moved times, filled-in misses)
  for (int i = 0; gap_roots_ && i < contacts_; ++i) {
    if (rf[static_cast<std::size_t>(gap_root0_ + i)] != 0) crossings.push_back(i);
  }
  notifyFlowed();  // the smooth phase up to this instant (after any move back to a crossing)
  if (gap_roots.empty() && lambda_roots.empty() && slave_hits.empty() && slave_released.empty()) {
    // A crossing where the gate does nothing is no event: the flow goes on without a restart.
    return !crossings.empty() && slaveCrossings(crossings);
  }
  emit(SampleKind::BeforeEvent);
  if (!gap_roots.empty() || !lambda_roots.empty()) {
    const std::size_t before = result_.log.size();
    resolveMaster(gap_roots, lambda_roots);
    if (has_slave_) applyLogEntries(before, result_.log.size(), slave_released);
    publishEvents();
  } else {
    if (!crossings.empty()) slaveCrossings(crossings);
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
  for (int i = 0; i < contacts_; ++i) {
    const bool stuck = master_stuck_[static_cast<std::size_t>(i)];
    if (stuck || isIn(gap_roots, i) || g(i) <= opt_.gap_tolerance) J.push_back(i);
  }
  if (J.empty()) return;
  const double v_unit = master_v_scale_ > 0.0 ? master_v_scale_ : 1.0;
  // The record of this instant for an observer of the master (the tangent dynamics).
  std::optional<MasterEventRecord> record;
  if (setup_.observer != nullptr) {
    record.emplace();
    record->t = t_;
    record->q_minus = q;
    record->u_minus = u;
    record->stuck_before = master_stuck_;
    record->gap_roots = gap_roots;
    record->lambda_roots = lambda_roots;
    record->closed = J;
    record->gamma_minus = gamma;
    record->velocity_scale = v_unit;
    record->law = sys_.impactLaw();
  }
  for (int i : J) {
    if (!master_stuck_[static_cast<std::size_t>(i)] &&
        gamma(i) < -opt_.contact_velocity_tolerance * v_unit) {
      I.push_back(i);
    }
  }
  const laws::ContactSet Jset(J);
  if (!I.empty()) {
    double fastest = 0.0;
    for (int i : I) fastest = std::max(fastest, -gamma(i));
    if (master_v_scale_ == 0.0) master_v_scale_ = fastest;
    std::vector<int> cut;
    for (int i : I) {
      if (-gamma(i) < opt_.zeno_velocity_tolerance * master_v_scale_) cut.push_back(i);
    }
    master_v_scale_ = std::max(master_v_scale_, fastest);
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
    if (record) {
      record->impacting = I;
      record->cut = cut;
      record->law = law;
      record->outcome = out;
    }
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
    for (int i = 0; i < contacts_; ++i) {
      if (master_stuck_[static_cast<std::size_t>(i)]) on_surface.push_back(i);
    }
    std::sort(on_surface.begin(), on_surface.end());
    const Eigen::VectorXd dq = projectPositions(sys_, laws::ContactSet(on_surface), t_, q);
    changeMasterPosition(dq);
    gamma = sys_.constraintVelocity(u, t_);
  }
  // Candidates for persistent contact: closed contacts with gamma = 0 (stuck ones, and those an
  // impact left at rest), except the ones whose contact force just reached zero. A stuck
  // contact that the impact law sent off the constraint (gamma_i+ > 0: an impact of a contact G
  // couples to it pushed it away) leaves now; projecting its velocity back to gamma_i = 0 would
  // apply an adhesive impulse the law did not give (docs/simulation.md, step 3).
  std::vector<int> P;
  for (int i : J) {
    if (isIn(lambda_roots, i)) continue;
    const double tol = opt_.contact_velocity_tolerance * v_unit;
    const bool stuck_held =
        master_stuck_[static_cast<std::size_t>(i)] && !(!I.empty() && gamma(i) > tol);
    if (stuck_held || std::abs(gamma(i)) <= tol) P.push_back(i);
  }
  if (record) record->candidates = P;
  std::vector<bool> stuck(static_cast<std::size_t>(contacts_), false);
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
    for (int i = 0; i < contacts_; ++i) {
      if (stuck[static_cast<std::size_t>(i)]) opened.push_back(i);
    }
    std::sort(opened.begin(), opened.end());
    opened.erase(std::unique(opened.begin(), opened.end()), opened.end());
    const laws::ContactSet O(opened);
    changeMasterPosition(projectPositions(sys_, O, t_, q));
    changeMasterVelocity(projectVelocities(sys_, O, t_, u));
  }
  gamma = sys_.constraintVelocity(u, t_);
  for (int i = 0; i < contacts_; ++i) {
    const auto ii = static_cast<std::size_t>(i);
    if (master_stuck_[ii] && !stuck[ii])
      result_.log.append({t_, i, EventKind::Open, gamma(i), gamma(i)});
    if (!master_stuck_[ii] && stuck[ii]) {
      result_.log.append({t_, i, EventKind::Close, gamma(i), gamma(i)});
      sequences_.reset(i);
    }
  }
  master_stuck_ = stuck;
  if (record) {
    record->q_plus = y_.head(f_);
    record->u_plus = y_.segment(f_, f_);
    record->stuck_after = master_stuck_;
    setup_.observer->event(*record);
  }
}

void HybridEngine::applyLogEntries(std::size_t first, std::size_t last,
                                   const std::vector<int>& released) {
  const auto& ev = eventLog().events();
  std::vector<bool> chi = slave_clutch_;  // chi_i(t) = 1 on closed intervals ...
  bool impact = false;
  std::vector<int> closes;
  // The master replaced the unresolved rest of an accumulating impact sequence by one
  // completely inelastic impact (the Zeno cut): the slave's impacts of that sequence are
  // replaced the same way, so that a synchronised slave stays synchronised through the cut.
  laws::ImpactLaw law = slave_law_;
  const bool sync_before = gate_sync_;
  std::vector<bool> rejected =
      gated_ ? gateInstant(first, last) : std::vector<bool>(static_cast<std::size_t>(contacts_));
  if (gap_roots_) {
    // Entries a move applied at an earlier crossing of the slave are skipped; with `move`, an
    // accepted impact the slave has not reached yet (g_s,i > 0, approaching) waits for its own
    // crossing (slaveCrossings), at most tau_i = window_i / |gamma_s,i|.
    std::vector<bool> closes_here(static_cast<std::size_t>(contacts_), false);
    for (std::size_t k = first; k < last; ++k) {
      const auto c = static_cast<std::size_t>(ev[k].contact);
      if (consumed_[k]) rejected[c] = true;
      if (ev[k].kind == EventKind::Close || ev[k].kind == EventKind::Accumulation)
        closes_here[c] = true;
    }
    if (setup_.slave_options.gating.move && sync_before) {
      slaveState(y_, q_s_, u_s_);
      const Eigen::VectorXd gap = sys_.gap(q_s_, t_);
      const Eigen::VectorXd gamma = sys_.constraintVelocity(u_s_, t_);
      for (std::size_t k = first; k < last; ++k) {
        if (ev[k].kind != EventKind::Impact || consumed_[k]) continue;
        const int i = ev[k].contact;
        const auto c = static_cast<std::size_t>(i);
        if (rejected[c] || closes_here[c] || slave_clutch_[c]) continue;
        if (!(gap(i) > 0.0 && gamma(i) < 0.0)) continue;
        pending_deadline_[c] = t_ + gate_window_now_(i) / std::abs(gamma(i));
        pending_measured_[c] = t_;
        rejected[c] = true;  // not now: at the crossing
      }
    }
  }
  for (std::size_t k = first; k < last; ++k) {
    const auto c = static_cast<std::size_t>(ev[k].contact);
    if (rejected[c] && (ev[k].kind == EventKind::Impact || ev[k].kind == EventKind::Accumulation))
      continue;     // the gate's rejection: the slave ignores this impact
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
  if (impact && !Js.empty()) slaveImpact(Js, law);
  for (std::size_t k = first; k < last; ++k) {
    const auto c = static_cast<std::size_t>(ev[k].contact);
    if (ev[k].kind == EventKind::Close) slave_clutch_[c] = true;
    if (ev[k].kind == EventKind::Open) {
      slave_clutch_[c] = false;
      slave_stuck_[c] = false;
    }
  }
  resolveSlaveClutches(released);
}

void HybridEngine::slaveImpact(const laws::ContactSet& Js, const laws::ImpactLaw& law) {
  slaveState(y_, q_s_, u_s_);
  const Eigen::VectorXd gamma_s = sys_.constraintVelocity(u_s_, t_);
  double fastest = 0.0;
  for (int j : Js) fastest = std::max(fastest, std::abs(gamma_s(j)));
  slave_v_scale_ = std::max(slave_v_scale_, fastest);
  const laws::ImpactOutcome out = laws::applyImpactLaw(law, sys_.delassus(), gamma_s, Js, opt_.lcp);
  changeSlaveVelocity(sys_.massInverseW() * out.Lambda);
  ++result_.slave.impacts;
  for (int j : Js) {
    if (gap_roots_) last_applied_[static_cast<std::size_t>(j)] = t_;
  }
  const double scale = slave_v_scale_ > 0.0 ? slave_v_scale_ : 1.0;
  for (int j : Js) {
    if (out.gamma_plus(j) < -setup_.slave_options.inadmissible_tolerance * scale) {
      if (result_.slave.inadmissible_impacts == 0) result_.slave.first_inadmissible_t = t_;
      ++result_.slave.inadmissible_impacts;
      result_.slave.worst_inadmissible_gamma =
          std::min(result_.slave.worst_inadmissible_gamma, out.gamma_plus(j));
    }
  }
}

double HybridEngine::gateVhat() const {
  double V_hat = 0.0;
  for (const double r : gate_rho2_) V_hat = std::max(V_hat, r);
  return V_hat;
}

double HybridEngine::gateWindow(int i) const {
  const GatingOptions& g = setup_.slave_options.gating;
  if (static_cast<int>(gate_rho2_.size()) < g.memory)
    return std::numeric_limits<double>::infinity();
  return g.ratio * std::sqrt(2.0 * gate_c_(i) * gateVhat()) + g.floor;
}

void HybridEngine::updateGateSync() {
  const GatingOptions& g = setup_.slave_options.gating;
  gate_sync_ =
      gap_roots_ && static_cast<int>(gate_rho2_.size()) >= g.memory && gateVhat() <= g.sync_v;
}

bool HybridEngine::slaveCrossings(const std::vector<int>& contacts) {
  // docs/robustness.md, "Moved times and filled-in misses". The slave's gap g_s,i came down
  // through 0 at t_ while the gate counts it as synchronised.
  const GatingOptions& g = setup_.slave_options.gating;
  const auto& ev = eventLog().events();
  slaveState(y_, q_s_, u_s_);
  const Eigen::VectorXd gamma = sys_.constraintVelocity(u_s_, t_);
  std::vector<bool> hit(static_cast<std::size_t>(contacts_), false);
  bool any = false;
  for (int i : contacts) {
    const auto c = static_cast<std::size_t>(i);
    if (slave_clutch_[c] || !(gamma(i) < 0.0)) continue;
    const double window = gateWindow(i);
    const double tau = window / std::abs(gamma(i));
    // a) a measured impact that waits for this crossing (move)
    if (!std::isnan(pending_deadline_[c])) {
      const double measured = pending_measured_[c];
      const bool in_time = t_ <= pending_deadline_[c];
      pending_deadline_[c] = pending_measured_[c] = std::numeric_limits<double>::quiet_NaN();
      if (in_time) {
        hit[c] = any = true;
        ++result_.slave.gate_moved;
        result_.slave.gate.push_back(
            {t_, i, t_ - measured, window, true, GateAction::Moved, measured});
        continue;
      }
      ++result_.slave.gate_move_dropped;
      result_.slave.gate.push_back(
          {t_, i, t_ - measured, window, true, GateAction::MoveDropped, measured});
    }
    // b) a measured impact of contact i reported within tau after the crossing
    std::size_t found = ev.size();
    bool closes = false;
    for (std::size_t k = log_cursor_; k < ev.size() && ev[k].t <= t_ + tau; ++k) {
      if (ev[k].contact != i) continue;
      if (ev[k].kind == EventKind::Impact && !consumed_[k] && found == ev.size()) found = k;
      if (ev[k].kind == EventKind::Close || ev[k].kind == EventKind::Accumulation) closes = true;
    }
    if (found < ev.size()) {
      if (!g.move || closes) continue;  // the measured impact is applied when it comes
      const double tm = ev[found].t;
      for (std::size_t k = found; k < ev.size() && ev[k].t == tm; ++k) {
        if (ev[k].contact == i) consumed_[k] = true;
      }
      // The gate's residual of the measured impact: the slave's gap it would have had there.
      const double residual = std::abs(gamma(i)) * (tm - t_);
      gate_rho2_.push_back(residual * residual / (2.0 * gate_c_(i)));
      while (static_cast<int>(gate_rho2_.size()) > g.memory) gate_rho2_.pop_front();
      gate_streak_ = 0;
      ++result_.slave.gate_accepted;
      ++result_.slave.gate_moved;
      result_.slave.gate.push_back({t_, i, t_ - tm, window, true, GateAction::Moved, tm});
      hit[c] = any = true;
      continue;
    }
    // c) nothing measured within tau on either side: a missed detection (fill)
    if (g.fill && last_applied_[c] < t_ - tau) {
      ++result_.slave.gate_filled;
      result_.slave.gate.push_back({t_, i, 0.0, window, true, GateAction::Filled, t_});
      hit[c] = any = true;
    }
  }
  if (!any) return false;
  emit(SampleKind::BeforeEvent);
  slaveImpact(laws::ContactSet::fromMask(hit), slave_law_);
  resolveSlaveClutches({});
  updateGateSync();
  countEvent();
  emit(SampleKind::AfterEvent);
  return true;
}

std::vector<bool> HybridEngine::gateInstant(std::size_t first, std::size_t last) {
  // docs/robustness.md, "The gated observer": |g_s,i| <= ratio sqrt(2 c_i V_hat) + floor.
  const auto& ev = eventLog().events();
  const GatingOptions& g = setup_.slave_options.gating;
  std::vector<bool> rejected(static_cast<std::size_t>(contacts_), false);
  std::vector<bool> seen(static_cast<std::size_t>(contacts_), false);
  slaveState(y_, q_s_, u_s_);
  const Eigen::VectorXd gap = sys_.gap(q_s_, t_);
  double V_hat = 0.0;
  for (const double r : gate_rho2_) V_hat = std::max(V_hat, r);
  const bool warm_up = static_cast<int>(gate_rho2_.size()) < g.memory;
  std::vector<double> rho2;
  for (std::size_t k = first; k < last; ++k) {
    if (ev[k].kind != EventKind::Impact) continue;
    if (!consumed_.empty() && consumed_[k]) continue;  // moved to an earlier crossing
    const auto c = static_cast<std::size_t>(ev[k].contact);
    if (seen[c]) continue;  // one decision per contact and instant
    seen[c] = true;
    const double ci = gate_c_(ev[k].contact);
    const double window = warm_up ? std::numeric_limits<double>::infinity()
                                  : g.ratio * std::sqrt(2.0 * ci * V_hat) + g.floor;
    const bool accept = std::abs(gap(ev[k].contact)) <= window;
    if (gap_roots_) gate_window_now_(ev[k].contact) = window;
    result_.slave.gate.push_back({t_, ev[k].contact, gap(ev[k].contact), window, accept});
    if (accept) {
      ++result_.slave.gate_accepted;
      rho2.push_back(gap(ev[k].contact) * gap(ev[k].contact) / (2.0 * ci));
    } else {
      ++result_.slave.gate_rejected;
      rejected[c] = true;
    }
  }
  // The estimate takes this instant's residuals after all its decisions (one V_hat per instant).
  for (const double r : rho2) {
    gate_rho2_.push_back(r);
    while (static_cast<int>(gate_rho2_.size()) > g.memory) gate_rho2_.pop_front();
  }
  // A streak of rejections with nothing accepted between them is the gate locking itself out
  // (GatingOptions::reopen_after): forget V_hat and accept the next `memory` impacts.
  if (!rho2.empty()) {
    gate_streak_ = 0;
  } else {
    gate_streak_ += static_cast<int>(std::count(rejected.begin(), rejected.end(), true));
    if (g.reopen_after > 0 && gate_streak_ >= g.reopen_after) {
      gate_rho2_.clear();
      gate_streak_ = 0;
      ++result_.slave.gate_reopened;
    }
  }
  updateGateSync();
  return rejected;
}

void HybridEngine::resolveSlaveClutches(const std::vector<int>& released) {
  slaveState(y_, q_s_, u_s_);
  Eigen::VectorXd q_s = q_s_;
  Eigen::VectorXd u_s = u_s_;
  const Eigen::VectorXd gamma_s = sys_.constraintVelocity(u_s, t_);
  const double scale = slave_v_scale_ > 0.0 ? slave_v_scale_ : 1.0;
  std::vector<int> P;
  for (int i = 0; i < contacts_; ++i) {
    const auto ii = static_cast<std::size_t>(i);
    if (!slave_clutch_[ii]) continue;
    if (std::find(released.begin(), released.end(), i) != released.end()) continue;
    if (slave_stuck_[ii] || std::abs(gamma_s(i)) <= opt_.contact_velocity_tolerance * scale)
      P.push_back(i);
  }
  std::vector<bool> stuck(static_cast<std::size_t>(contacts_), false);
  if (!P.empty()) {
    const laws::ContactSet Pset(P);
    const Eigen::VectorXd du = projectVelocities(sys_, Pset, t_, u_s);
    changeSlaveVelocity(du);
    const ContactForceDecision d = decideClosedContacts(sys_, Pset, freeAcceleration(q_s, u_s), t_,
                                                        opt_.force_tolerance, opt_.lcp);
    for (int i : d.stuck) {
      const auto ii = static_cast<std::size_t>(i);
      stuck[ii] = true;
      if (!slave_stuck_[ii]) ++result_.slave.clutch_sticks;
    }
  }
  // A released clutch starts with gamma_s,i = 0 exactly.
  if (!released.empty()) {
    std::vector<int> R;
    for (int i : released) {
      if (slave_clutch_[static_cast<std::size_t>(i)]) R.push_back(i);
    }
    for (int i = 0; i < contacts_; ++i) {
      if (stuck[static_cast<std::size_t>(i)]) R.push_back(i);
    }
    std::sort(R.begin(), R.end());
    R.erase(std::unique(R.begin(), R.end()), R.end());
    if (!R.empty()) changeSlaveVelocity(projectVelocities(sys_, laws::ContactSet(R), t_, u_s));
  }
  slave_stuck_ = stuck;
}

}  // namespace impactkit::core::detail
