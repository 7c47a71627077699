#include "impactkit/proofs_checks/corollary1_continuity.hpp"

#include <fmt/format.h>
#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <random>

#include "impactkit/core/master_simulation.hpp"
#include "impactkit/core/slave_simulation.hpp"

namespace impactkit::proofs_checks {
namespace {

constexpr double kPi = 3.14159265358979323846;

// The energy norm sqrt(2 V) of eq. 30 of a state difference.
double energyDistance(const core::LinearLagrangianSystem& s, const Eigen::VectorXd& dq,
                      const Eigen::VectorXd& du) {
  return std::sqrt(2.0 * s.incrementalEnergy(dq, du));
}

// A random direction of unit energy norm.
core::InitialState randomDirection(const core::LinearLagrangianSystem& s, std::mt19937_64& rng) {
  std::normal_distribution<double> n01(0.0, 1.0);
  const int f = s.dofs();
  core::InitialState d{Eigen::VectorXd(f), Eigen::VectorXd(f)};
  for (int i = 0; i < f; ++i) {
    d.q0(i) = n01(rng);
    d.u0(i) = n01(rng);
  }
  const double norm = energyDistance(s, d.q0, d.u0);
  d.q0 /= norm;
  d.u0 /= norm;
  return d;
}

// Free flight (no contact forces) M u' + C u + K q = f(t), state (q, u).
struct FreeState {
  Eigen::VectorXd q, u;
};

FreeState freeRate(const core::LinearLagrangianSystem& s, const FreeState& x, double t,
                   bool forced) {
  Eigen::VectorXd rhs = -(s.C() * x.u + s.K() * x.q);
  if (forced) rhs += s.forcing().value(t);
  return {x.u, s.massFactor().solve(rhs)};
}

// Classical RK4 from t0 to t1 (t1 < t0 integrates backwards) in `steps` steps; `visit` sees
// every step's state. Fixed steps keep the construction deterministic; 20000 steps per
// half-period make its error far below the smallest master delta.
template <class Visit>
FreeState rk4(const core::LinearLagrangianSystem& s, FreeState x, double t0, double t1, int steps,
              bool forced, Visit visit) {
  const double h = (t1 - t0) / steps;
  for (int k = 0; k < steps; ++k) {
    const double t = t0 + k * h;
    const auto k1 = freeRate(s, x, t, forced);
    const auto k2 = freeRate(s, {x.q + 0.5 * h * k1.q, x.u + 0.5 * h * k1.u}, t + 0.5 * h, forced);
    const auto k3 = freeRate(s, {x.q + 0.5 * h * k2.q, x.u + 0.5 * h * k2.u}, t + 0.5 * h, forced);
    const auto k4 = freeRate(s, {x.q + h * k3.q, x.u + h * k3.u}, t + h, forced);
    x.q += h / 6.0 * (k1.q + 2.0 * k2.q + 2.0 * k3.q + k4.q);
    x.u += h / 6.0 * (k1.u + 2.0 * k2.u + 2.0 * k3.u + k4.u);
    visit(x, t + h);
  }
  return x;
}

struct Graze {
  bool found = false;
  int contact = -1;
  double t_graze = 0.0;
  core::InitialState x;    // the grazing initial state
  core::InitialState dir;  // unit energy-norm perturbation that makes contact i impact
};

// Grazing state for contact i: at t* the state (q*, u*) has g_i = 0, gamma_i = 0 and an
// acceleration of g_i pointing away from the stop (a tangential touch); integrated backwards
// in free flight to t = 0, checking that every gap stays open on the way. The perturbation
// -w_i (w_i = M^-1 W e_i) of q at t*, carried back by the homogeneous flow, lowers g_i(t*)
// below zero: the direction that makes the master impact.
Graze findGraze(const core::LinearLagrangianSystem& s, const core::InitialState& x0,
                double window) {
  constexpr int kSteps = 20000;
  constexpr double kFd = 1e-6;  // central difference step for r''(t*)
  const double t_star = 0.5 * window;
  for (int i = 0; i < s.contacts(); ++i) {
    const Eigen::VectorXd Wi = s.W().col(i);
    const Eigen::VectorXd wi = s.massInverseW().col(i);
    const double Gii = Wi.dot(wi);
    Eigen::VectorXd q = x0.q0 - wi * (s.gap(x0.q0, t_star)(i) / Gii);
    Eigen::VectorXd u = x0.u0 - wi * (s.constraintVelocity(x0.u0, t_star)(i) / Gii);
    const double r_dd = (s.gapOffset().isZero() ? 0.0
                                                : (s.gapOffset().derivative(t_star + kFd)(i) -
                                                   s.gapOffset().derivative(t_star - kFd)(i)) /
                                                      (2.0 * kFd));
    auto accel = [&](const Eigen::VectorXd& qq) {
      return Wi.dot(freeRate(s, {qq, u}, t_star, true).u) + r_dd;
    };
    // Shift q within g_i = 0 along p = P(-K w_i) (P: projection on null(W_i^T)), which raises
    // the acceleration of g_i by |P K w_i|^2 per unit.
    const Eigen::VectorXd Kw = s.K() * wi;
    const Eigen::VectorXd p = -(Kw - Wi * (Wi.dot(Kw) / Wi.squaredNorm()));
    const double a0 = accel(q);
    const double target = std::max(std::abs(a0), 1e-3);
    if (a0 < target) {
      const double gain = -Kw.dot(p);
      if (!(gain > 1e-12 * Kw.squaredNorm())) continue;  // no coupling to lift the contact away
      q += ((target - a0) / gain) * p;
    }
    bool open = true;
    const auto back = rk4(s, {q, u}, t_star, 0.0, kSteps, true, [&](const FreeState& x, double t) {
      const Eigen::VectorXd g = s.gap(x.q, t);
      for (int j = 0; j < s.contacts(); ++j) {
        if (g(j) <= 0.0 && !(j == i && t > 0.99 * t_star)) open = false;
      }
    });
    if (!open) continue;
    const auto pert = rk4(s, {-wi, Eigen::VectorXd::Zero(s.dofs())}, t_star, 0.0, kSteps, false,
                          [](const FreeState&, double) {});
    const double norm = energyDistance(s, pert.q, pert.u);
    Graze g;
    g.found = true;
    g.contact = i;
    g.t_graze = t_star;
    g.x = {back.q, back.u};
    g.dir = {pert.q / norm, pert.u / norm};
    return g;
  }
  return {};
}

// The first event of contact i of a master run: (found, |gamma_i-| there).
std::pair<bool, double> firstEvent(const core::EventLog& log, int contact) {
  for (const auto& e : log.events()) {
    if (e.contact == contact) return {true, std::abs(e.gamma_minus)};
  }
  return {false, 0.0};
}

double naturalHalfPeriod(const core::LinearLagrangianSystem& s) {
  const Eigen::GeneralizedSelfAdjointEigenSolver<Eigen::MatrixXd> eig(s.K(), s.M(),
                                                                      Eigen::EigenvaluesOnly);
  if (eig.info() != Eigen::Success)
    throw std::runtime_error("corollary1_continuity: eigenvalues of (K, M) failed");
  const double lambda_min = eig.eigenvalues().minCoeff();
  if (!(lambda_min > 0.0))
    throw std::invalid_argument(
        "corollary1_continuity: graze_window = 0 needs K > 0; set graze_window");
  return kPi / std::sqrt(lambda_min);
}

}  // namespace

double SlavePairDistance::maxRatio() const {
  if (dist.empty()) return 0.0;
  return *std::max_element(dist.begin(), dist.end()) / dist.front();
}

SlavePairDistance slavePairDistance(const core::LinearLagrangianSystem& s,
                                    const core::EventLog& log, const core::InitialState& a,
                                    const core::InitialState& b, double t_end,
                                    const core::SimulationOptions& options) {
  std::vector<Eigen::VectorXd> qa, ua;
  core::RunHooks ha;
  ha.on_sample = [&](const core::Sample& x) {
    if (x.kind != core::SampleKind::Grid) return;
    qa.push_back(x.q_s);
    ua.push_back(x.u_s);
  };
  (void)core::simulateSlave(s, log, a, t_end, options, {}, ha);
  SlavePairDistance r;
  std::size_t k = 0;
  core::RunHooks hb;
  hb.on_sample = [&](const core::Sample& x) {
    if (x.kind != core::SampleKind::Grid || k >= qa.size()) return;
    r.t.push_back(x.t);
    r.dist.push_back(energyDistance(s, qa[k] - x.q_s, ua[k] - x.u_s));
    ++k;
  };
  (void)core::simulateSlave(s, log, b, t_end, options, {}, hb);
  return r;
}

CheckResult checkCorollary1(const core::LinearLagrangianSystem& s, const Corollary1Options& o) {
  if (o.deltas.empty())
    throw std::invalid_argument("corollary1_continuity: deltas must not be empty");
  if (o.directions < 1)
    throw std::invalid_argument("corollary1_continuity: directions must be >= 1");
  for (double d : o.deltas) {
    if (!(d > 0.0)) throw std::invalid_argument("corollary1_continuity: every delta must be > 0");
  }
  for (double d : o.master_deltas) {
    if (!(d > 0.0))
      throw std::invalid_argument("corollary1_continuity: every master delta must be > 0");
  }
  CheckResult r;
  r.name = "corollary1_continuity";
  r.claim =
      "Corollary 1: under a given chi (A1-A3) slave solutions depend continuously on the initial "
      "state: the energy "
      "distance of two slaves never exceeds its initial value; contrast (after Corollary 1, [45]): "
      "the master with "
      "geometric constraints near a grazing trajectory does not";
  const auto& master = s.description().master;
  if (!o.log && !master) {
    r.status = CheckStatus::NotApplicable;
    r.message = "the system has no master initial state (and no log was given) to produce chi";
    return r;
  }
  const core::EventLog log =
      o.log ? *o.log : core::simulateMaster(s, *master, o.t_end, o.simulation).log;
  const int f = s.dofs();
  const core::InitialState base =
      o.base ? *o.base
             : (s.description().slave
                    ? *s.description().slave
                    : core::InitialState{Eigen::VectorXd::Zero(f), Eigen::VectorXd::Zero(f)});
  const double scale = std::max(1.0, energyDistance(s, base.q0, base.u0));
  const double allowance = o.integration_slack * scale;

  // (a) slave pairs.
  std::mt19937_64 rng(o.seed);
  bool pass = true;
  double worst_excess = -INFINITY;
  std::string slave_msg;
  for (double delta : o.deltas) {
    double worst_ratio = 0.0, worst_t = 0.0;
    for (int d = 0; d < o.directions; ++d) {
      const auto dir = randomDirection(s, rng);
      const core::InitialState b{base.q0 + delta * dir.q0, base.u0 + delta * dir.u0};
      const auto run = slavePairDistance(s, log, base, b, o.t_end, o.simulation);
      for (std::size_t k = 0; k < run.dist.size(); ++k) {
        const double excess = run.dist[k] - run.dist.front();
        worst_excess = std::max(worst_excess, excess / delta);
        if (run.dist[k] / run.dist.front() > worst_ratio) {
          worst_ratio = run.dist[k] / run.dist.front();
          worst_t = run.t[k];
        }
        pass = pass && excess <= allowance;
      }
    }
    r.figures[fmt::format("slave_max_ratio_delta_{:.0e}", delta)] = worst_ratio;
    slave_msg +=
        fmt::format("delta {:.0e}: sup dist(t)/dist(0) = {:.9f}{}; ", delta, worst_ratio,
                    worst_ratio > 1.0 ? fmt::format(" at t = {:.4g} s", worst_t) : std::string());
  }
  r.figures["slave_max_relative_excess"] = worst_excess;
  r.figures["integration_slack_absolute"] = allowance;
  r.figures["log_events"] = static_cast<double>(log.size());
  r.status = pass ? CheckStatus::Pass : CheckStatus::Fail;
  r.message = fmt::format(
      "(a) {} slave pairs per delta under a log of {} events over {} s: {}allowance {:.1e} "
      "(absolute). ",
      o.directions, log.size(), o.t_end, slave_msg, allowance);

  // (b) the master contrast.
  if (!o.master_contrast || !master || o.master_deltas.empty()) {
    r.message += "(b) master contrast not computed.";
    return r;
  }
  const double window = o.graze_window > 0.0 ? o.graze_window : naturalHalfPeriod(s);
  const Graze g = findGraze(s, *master, window);
  r.figures["graze_window"] = window;
  r.figures["master_contrast_shown"] = 0.0;
  if (!g.found) {
    r.message +=
        "(b) master contrast not shown: no contact admits a grazing state reached in free flight "
        "from the master's "
        "initial state (see the header).";
    return r;
  }
  const double T = 2.0 * g.t_graze;
  const core::InitialState& xg = g.x;
  const auto graze_run = core::simulateMaster(s, xg, T, o.simulation);
  // The touch itself: an event of contact i up to t* (later impacts are the run's own business).
  bool graze_hits = false;
  double graze_v = 0.0;
  for (const auto& e : graze_run.log.events()) {
    if (e.contact == g.contact && e.t <= 1.01 * g.t_graze) {
      graze_hits = true;
      graze_v = std::max(graze_v, std::abs(e.gamma_minus));
    }
  }
  r.figures["graze_contact"] = g.contact;
  r.figures["graze_time"] = g.t_graze;
  r.figures["graze_impact_velocity"] = graze_hits ? graze_v : 0.0;
  r.figures["graze_T"] = T;
  double first_ratio = NAN, last_ratio = NAN, worst_slave = 0.0;
  std::string master_msg;
  for (double delta : o.master_deltas) {
    const core::InitialState xp{xg.q0 + delta * g.dir.q0, xg.u0 + delta * g.dir.u0};
    const auto run = core::simulateMaster(s, xp, T, o.simulation);
    const auto [hits, v_imp] = firstEvent(run.log, g.contact);
    const double d0 = energyDistance(s, xp.q0 - xg.q0, xp.u0 - xg.u0);
    const double dT = energyDistance(s, run.final_state.q_m - graze_run.final_state.q_m,
                                     run.final_state.u_m - graze_run.final_state.u_m);
    const auto slaves = slavePairDistance(s, graze_run.log, xg, xp, T, o.simulation);
    const double slave_ratio = slaves.dist.back() / slaves.dist.front();
    worst_slave = std::max(worst_slave, slaves.maxRatio());
    const double ratio = dT / d0;
    if (std::isnan(first_ratio)) first_ratio = ratio;
    last_ratio = ratio;
    r.figures[fmt::format("master_ratio_delta_{:.0e}", delta)] = ratio;
    r.figures[fmt::format("slave_ratio_delta_{:.0e}", delta)] = slave_ratio;
    master_msg += fmt::format(
        "delta {:.0e}: master dist(T)/dist(0) = {:.4g} ({}, |gamma-| = {:.2e}), slave {:.4f}; ",
        delta, ratio, hits ? "impacts" : "NO impact", v_imp, slave_ratio);
  }
  const double growth = last_ratio / first_ratio;
  const bool shown =
      growth >= o.growth_factor && worst_slave <= 1.0 + allowance / o.master_deltas.back();
  r.figures["master_ratio_growth"] = growth;
  r.figures["slave_contrast_max_ratio"] = worst_slave;
  r.figures["master_contrast_shown"] = shown ? 1.0 : 0.0;
  r.message += fmt::format(
      "(b) master from a state grazing contact {} at t = {:.3g} s (impact velocity there {:.2e}) "
      "vs "
      "perturbed towards the stop, distance at "
      "T = {:.3g} s: {}growth of dist(T)/dist(0) from the largest to the smallest delta {:.3g} "
      "({}; Lipschitz dependence would "
      "keep it bounded, a graze gives delta^-1/2); slaves under the grazing run's chi: sup "
      "dist/dist(0) = {:.6f}.",
      g.contact, g.t_graze, graze_hits ? graze_v : 0.0, T, master_msg, growth,
      shown ? "no continuous (Lipschitz) dependence shown" : "not shown", worst_slave);
  return r;
}

}  // namespace impactkit::proofs_checks
