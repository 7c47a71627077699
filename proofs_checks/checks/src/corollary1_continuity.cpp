#include "impactkit/proofs_checks/corollary1_continuity.hpp"

#include <fmt/format.h>
#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <random>

#include "impactkit/core/engine/master_simulation.hpp"
#include "impactkit/core/engine/slave_simulation.hpp"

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

// The contact of the first impact of a run: -1 none, -2 two contacts at the same instant.
int firstImpact(const core::EventLog& log) {
  const auto& ev = log.events();
  for (std::size_t k = 0; k < ev.size(); ++k) {
    if (ev[k].kind != core::EventKind::Impact) continue;
    for (std::size_t l = k + 1; l < ev.size() && ev[l].t == ev[k].t; ++l) {
      if (ev[l].kind == core::EventKind::Impact && ev[l].contact != ev[k].contact) return -2;
    }
    return ev[k].contact;
  }
  return -1;
}

// M^-1 W_J and G_JJ for J = {i, j}.
struct PairBlock {
  Eigen::MatrixXd MinvW;  // f x 2
  Eigen::Matrix2d G;
};

PairBlock pairBlock(const core::LinearLagrangianSystem& s, int i, int j) {
  PairBlock b;
  b.MinvW.resize(s.dofs(), 2);
  b.MinvW.col(0) = s.massInverseW().col(i);
  b.MinvW.col(1) = s.massInverseW().col(j);
  b.G(0, 0) = s.W().col(i).dot(b.MinvW.col(0));
  b.G(0, 1) = s.W().col(i).dot(b.MinvW.col(1));
  b.G(1, 0) = b.G(0, 1);
  b.G(1, 1) = s.W().col(j).dot(b.MinvW.col(1));
  return b;
}

// Part (c): a corner of the most coupled pair, reached in free flight from a projection of the
// master's initial state x0; t* = a quarter of the shortest natural period (or 1/16 of it if a
// gap closes on the way back).
std::optional<CornerState> findCorner(const core::LinearLagrangianSystem& s,
                                      const core::InitialState& x0, double speed) {
  int bi = -1, bj = -1;
  double best = -1.0;
  const Eigen::MatrixXd& G = s.delassus();
  for (int i = 0; i < s.contacts(); ++i) {
    for (int j = i + 1; j < s.contacts(); ++j) {
      const double c = std::abs(G(i, j)) / std::sqrt(G(i, i) * G(j, j));
      if (c > best) {
        best = c;
        bi = i;
        bj = j;
      }
    }
  }
  if (bi < 0) return std::nullopt;
  const Eigen::GeneralizedSelfAdjointEigenSolver<Eigen::MatrixXd> eig(s.K(), s.M(),
                                                                      Eigen::EigenvaluesOnly);
  if (eig.info() != Eigen::Success)
    throw std::runtime_error("corollary1_continuity: eigenvalues of (K, M) failed");
  const double omega_max = std::sqrt(eig.eigenvalues().maxCoeff());
  const PairBlock b = pairBlock(s, bi, bj);
  const Eigen::LDLT<Eigen::Matrix2d> Gf(b.G);
  for (const double fraction : {0.5, 0.125}) {
    const double t_star = fraction * kPi / omega_max;
    const Eigen::VectorXd g = s.gap(x0.q0, t_star);
    const Eigen::VectorXd gamma = s.constraintVelocity(x0.u0, t_star);
    const Eigen::Vector2d gJ(g(bi), g(bj));
    const Eigen::Vector2d target(-speed * std::sqrt(b.G(0, 0)), -speed * std::sqrt(b.G(1, 1)));
    const Eigen::Vector2d dgamma = Eigen::Vector2d(gamma(bi), gamma(bj)) - target;
    const core::InitialState at{x0.q0 - b.MinvW * Gf.solve(gJ), x0.u0 - b.MinvW * Gf.solve(dgamma)};
    auto c = cornerThrough(s, bi, bj, at, t_star);
    if (c) return c;
  }
  return std::nullopt;
}

}  // namespace

std::optional<CornerState> cornerThrough(const core::LinearLagrangianSystem& s, int i, int j,
                                         const core::InitialState& at, double t_corner) {
  constexpr int kSteps = 20000;
  constexpr double kCornerGapTolerance = 1e-9;  // relative to 1 + |q|_inf
  const int m = s.contacts();
  if (i == j || i < 0 || j < 0 || i >= m || j >= m)
    throw std::invalid_argument("cornerThrough: contacts i and j must be two distinct indices");
  if (!(t_corner > 0.0)) throw std::invalid_argument("cornerThrough: t_corner must be > 0");
  if (at.q0.size() != s.dofs() || at.u0.size() != s.dofs())
    throw std::invalid_argument("cornerThrough: the corner state must have f entries");
  const Eigen::VectorXd g = s.gap(at.q0, t_corner);
  const Eigen::VectorXd gamma = s.constraintVelocity(at.u0, t_corner);
  const double gap_tol = kCornerGapTolerance * (1.0 + at.q0.cwiseAbs().maxCoeff());
  if (std::abs(g(i)) > gap_tol || std::abs(g(j)) > gap_tol)
    throw std::invalid_argument("cornerThrough: g_i and g_j must be 0 at the corner");
  if (!(gamma(i) < 0.0 && gamma(j) < 0.0))
    throw std::invalid_argument("cornerThrough: both contacts must approach (gamma < 0)");
  bool open = true;
  const auto back =
      rk4(s, {at.q0, at.u0}, t_corner, 0.0, kSteps, true, [&](const FreeState& x, double t) {
        const Eigen::VectorXd gt = s.gap(x.q, t);
        for (int k = 0; k < m; ++k) {
          const bool at_corner = (k == i || k == j) && t > 0.99 * t_corner;
          if (gt(k) <= 0.0 && !at_corner) open = false;
        }
      });
  if (!open) return std::nullopt;
  // q shifted by M^-1 W_J G_JJ^-1 (e_i - e_j) at t*: g_i + 1, g_j - 1, the other gaps as they
  // come; carried back by the homogeneous flow (differences of solutions of the forced flow).
  const PairBlock b = pairBlock(s, i, j);
  const Eigen::VectorXd dq = b.MinvW * b.G.ldlt().solve(Eigen::Vector2d(1.0, -1.0));
  const auto pert = rk4(s, {dq, Eigen::VectorXd::Zero(s.dofs())}, t_corner, 0.0, kSteps, false,
                        [](const FreeState&, double) {});
  const double norm = energyDistance(s, pert.q, pert.u);
  CornerState c;
  c.i = i;
  c.j = j;
  c.coupling = b.G(0, 1) / std::sqrt(b.G(0, 0) * b.G(1, 1));
  c.t_corner = t_corner;
  c.corner = at;
  c.x = {back.q, back.u};
  c.dir = {pert.q / norm, pert.u / norm};
  return c;
}

CornerJump cornerJump(const core::LinearLagrangianSystem& s, const CornerState& c,
                      const std::vector<double>& deltas, double T,
                      const core::SimulationOptions& options) {
  if (!(T > c.t_corner)) throw std::invalid_argument("cornerJump: T must exceed t_corner");
  CornerJump r;
  r.T = T;
  for (const double delta : deltas) {
    if (!(delta > 0.0)) throw std::invalid_argument("cornerJump: every delta must be > 0");
    const core::InitialState xm{c.x.q0 - delta * c.dir.q0, c.x.u0 - delta * c.dir.u0};
    const core::InitialState xp{c.x.q0 + delta * c.dir.q0, c.x.u0 + delta * c.dir.u0};
    const auto rm = core::simulateMaster(s, xm, T, options);
    const auto rp = core::simulateMaster(s, xp, T, options);
    r.deltas.push_back(delta);
    r.dist0.push_back(energyDistance(s, xp.q0 - xm.q0, xp.u0 - xm.u0));
    r.distT.push_back(energyDistance(s, rp.final_state.q_m - rm.final_state.q_m,
                                     rp.final_state.u_m - rm.final_state.u_m));
    r.first_minus.push_back(firstImpact(rm.log));
    r.first_plus.push_back(firstImpact(rp.log));
  }
  return r;
}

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
    r.e_end = qa[k] - x.q_s;
    r.v_end = ua[k] - x.u_s;
    r.t.push_back(x.t);
    r.dist.push_back(energyDistance(s, r.e_end, r.v_end));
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
  [&] {
    if (!o.master_contrast || !master || o.master_deltas.empty()) {
      r.message += "(b) master contrast not computed.";
      return;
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
      return;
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
  }();

  // (c) corner impacts (>= 2 contacts).
  if (!o.master_contrast || !master || o.master_deltas.empty()) return r;
  if (s.contacts() < 2) {
    r.message += " (c) corner impacts: not applicable (one contact).";
    return r;
  }
  const double speed = o.corner_speed > 0.0 ? o.corner_speed : [&] {
    const double v = std::sqrt(master->u0.dot(s.M() * master->u0));
    return v > 0.0 ? v : 1.0;
  }();
  const auto corner = findCorner(s, *master, speed);
  r.figures["corner_order_matters"] = 0.0;
  if (!corner) {
    r.message +=
        " (c) corner not shown: no corner of the most coupled pair is reached in free flight "
        "from the master's initial state.";
    return r;
  }
  const auto jump = cornerJump(s, *corner, o.master_deltas, 2.0 * corner->t_corner, o.simulation);
  r.figures["corner_contact_i"] = corner->i;
  r.figures["corner_contact_j"] = corner->j;
  r.figures["corner_coupling"] = corner->coupling;
  r.figures["corner_time"] = corner->t_corner;
  r.figures["corner_speed"] = speed;
  r.figures["corner_T"] = jump.T;
  std::string corner_msg;
  bool orders_ok = true;
  for (std::size_t k = 0; k < jump.deltas.size(); ++k) {
    r.figures[fmt::format("corner_dist_T_delta_{:.0e}", jump.deltas[k])] = jump.distT[k];
    orders_ok = orders_ok && jump.first_minus[k] == corner->i && jump.first_plus[k] == corner->j;
    corner_msg += fmt::format("delta {:.0e}: dist(T) = {:.4g} (dist(0) = {:.1e}); ", jump.deltas[k],
                              jump.distT[k], jump.dist0[k]);
  }
  const double last = jump.distT.back();
  const bool matters = last > o.corner_jump_fraction * speed;
  r.figures["corner_order_matters"] = matters ? 1.0 : 0.0;
  r.figures["corner_orders_as_built"] = orders_ok ? 1.0 : 0.0;
  r.message += fmt::format(
      " (c) corner of contacts {} and {} (normalised coupling G_ij/sqrt(G_ii G_jj) = {:.3g}) at "
      "t = {:.3g} s, approach speed {:.3g}, the two impact orders{} compared at T = {:.3g} s: "
      "{}{}.",
      corner->i, corner->j, corner->coupling, corner->t_corner, speed,
      orders_ok ? "" : " (NOT both realised as built)", jump.T, corner_msg,
      matters ? "the order matters: an outright jump (no continuous dependence)"
              : "the order does not matter (dist(T) -> 0 with delta)");
  return r;
}

}  // namespace impactkit::proofs_checks
