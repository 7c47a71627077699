#include "impactkit/proofs_checks/theorem1_ais.hpp"

#include <fmt/format.h>
#include <Eigen/QR>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "impactkit/proofs_checks/corollary1_continuity.hpp"

namespace impactkit::proofs_checks {
namespace {

struct RandomGap {
  double mean = 0.0;
  std::vector<double> a, w, p;
  [[nodiscard]] double operator()(double t) const {
    double g = mean;
    for (std::size_t k = 0; k < a.size(); ++k) g += a[k] * std::cos(w[k] * t + p[k]);
    return g;
  }
};

struct PairRun {
  std::vector<double> V;
  Eigen::VectorXd e_end, v_end;
};

// Two random slaves under one log; V between them on the output grid, and the final error.
PairRun runPair(const core::LinearLagrangianSystem& s, const core::EventLog& log,
                std::mt19937_64& rng, const Theorem1Options& o) {
  const int f = s.dofs();
  std::uniform_real_distribution<double> unit(-o.spread, o.spread);
  core::InitialState a{Eigen::VectorXd(f), Eigen::VectorXd(f)}, b = a;
  for (int i = 0; i < f; ++i) {
    a.q0(i) = unit(rng);
    a.u0(i) = unit(rng);
    b.q0(i) = unit(rng);
    b.u0(i) = unit(rng);
  }
  const SlavePairDistance d = slavePairDistance(s, log, a, b, o.t_end, o.simulation);
  PairRun r;
  r.V.reserve(d.dist.size());
  for (double x : d.dist) r.V.push_back(0.5 * x * x);  // dist = sqrt(2 V)
  r.e_end = d.e_end;
  r.v_end = d.v_end;
  return r;
}

double maxRelativeIncrease(const PairRun& r) {
  double worst = 0.0;
  for (std::size_t k = 1; k < r.V.size(); ++k)
    worst = std::max(worst, (r.V[k] - r.V[k - 1]) / r.V.front());
  return worst;
}

}  // namespace

core::EventLog randomSwitchingSignal(int contacts, double t_end, std::uint64_t seed,
                                     double time_tolerance) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  std::vector<RandomGap> gaps(static_cast<std::size_t>(contacts));
  for (auto& g : gaps) {
    double amplitude = 0.0;
    for (int k = 0; k < 3; ++k) {
      g.a.push_back(0.2 + u01(rng));
      g.w.push_back(0.3 + 2.0 * u01(rng));
      g.p.push_back(6.283185307179586 * u01(rng));
      amplitude += g.a.back();
    }
    g.mean = (0.3 + 0.5 * u01(rng)) * amplitude;  // 0 < mean < amplitude: closes and always reopens
  }
  struct Switch {
    double t;
    int contact;
    bool closes;
  };
  std::vector<Switch> switches;
  const double dt = 0.01;  // far below the gaps' shortest period (2 pi / 2.3 s)
  for (int i = 0; i < contacts; ++i) {
    const auto& g = gaps[static_cast<std::size_t>(i)];
    bool closed = g(0.0) <= 0.0;
    if (closed) switches.push_back({0.0, i, true});
    for (double t = dt; t <= t_end; t += dt) {
      const bool now = g(t) <= 0.0;
      if (now == closed) continue;
      double lo = t - dt, hi = t;
      while (hi - lo > time_tolerance) {
        const double mid = 0.5 * (lo + hi);
        ((g(mid) <= 0.0) == closed ? lo : hi) = mid;
      }
      switches.push_back({hi, i, now});
      closed = now;
    }
  }
  std::sort(switches.begin(), switches.end(),
            [](const Switch& x, const Switch& y) { return x.t < y.t; });
  core::EventLog log(contacts);
  for (const auto& sw : switches) {
    log.append(
        {sw.t, sw.contact, sw.closes ? core::EventKind::Close : core::EventKind::Open, NAN, NAN});
  }
  return log;
}

CheckResult checkTheorem1(const core::LinearLagrangianSystem& s, const Theorem1Options& o) {
  CheckResult r;
  r.name = "theorem1_ais";
  r.claim =
      "Theorem 1: under switching signals of class K^m (A1), with C > 0 (A2 bounded forcing) and a "
      "maximal "
      "monotone impact law (A3), any two slave solutions converge: V non-increasing and V -> 0";
  std::mt19937_64 rng(o.seed);
  double worst_increase = 0.0, worst_ratio = 0.0, best_rate = INFINITY;
  for (int p = 0; p < o.pairs; ++p) {
    const auto log =
        randomSwitchingSignal(s.contacts(), o.t_end, o.seed * 7919 + static_cast<std::uint64_t>(p));
    const auto run = runPair(s, log, rng, o);
    worst_increase = std::max(worst_increase, maxRelativeIncrease(run));
    const double ratio = run.V.back() / run.V.front();
    worst_ratio = std::max(worst_ratio, ratio);
    best_rate = std::min(best_rate, -std::log(std::max(ratio, 1e-300)) / o.t_end);
  }
  // The contrast: contact 0 held closed from t_hold on breaks A1.
  const double t_hold = o.hold_fraction * o.t_end;
  const auto base = randomSwitchingSignal(s.contacts(), o.t_end, o.seed * 7919 + 1000003ULL);
  const core::EventLog held = core::heldClosedFrom(base, 0, t_hold);
  const auto stalled = runPair(s, held, rng, o);
  const double stall_ratio = stalled.V.back() / stalled.V.front();
  // A stall: V stops decreasing (V(t_end) / V(t_end / 2) near 1) while the velocity error dies
  // out and an offset remains, as in the proof's limit (v -> 0, e -> c).
  const double stall_half = stalled.V.back() / stalled.V[stalled.V.size() / 2];
  const double held_rate = -std::log(std::max(stall_half, 1e-300)) / (0.5 * o.t_end);
  // eq. 40: K c = W lambda for the limit offset c: least-squares lambda, relative residual.
  const Eigen::VectorXd Kc = s.K() * stalled.e_end;
  const Eigen::VectorXd lambda = s.W().colPivHouseholderQr().solve(Kc);
  const double residual = (Kc - s.W() * lambda).norm() / std::max(Kc.norm(), 1e-300);
  const double v_over_e = std::sqrt(stalled.v_end.dot(s.M() * stalled.v_end)) /
                          std::max(std::sqrt(stalled.e_end.dot(s.K() * stalled.e_end)), 1e-300);

  r.figures = {{"pairs", o.pairs},
               {"t_end", o.t_end},
               {"max_relative_V_increase", worst_increase},
               {"increase_tolerance", o.increase_tolerance},
               {"max_V_end_over_V0", worst_ratio},
               {"min_observed_decay_rate", best_rate},
               {"held_V_end_over_V0", stall_ratio},
               {"held_V_end_over_V_half", stall_half},
               {"held_late_decay_rate", held_rate},
               {"held_offset_residual_Kc_in_range_W", residual},
               {"held_velocity_over_offset", v_over_e}};
  const bool ais = worst_increase <= o.increase_tolerance && worst_ratio <= o.decay_threshold;
  const bool contrast = held_rate < 0.1 * best_rate && v_over_e < 1e-2 && residual < 1e-3;
  // The status is Theorem 1's claim; the contrast is shown (figures, message), not required: with
  // weak damping the A1-breaking run may still be creeping towards its stall at t_end.
  r.figures["contrast_stalled"] = contrast ? 1.0 : 0.0;
  r.status = ais ? CheckStatus::Pass : CheckStatus::Fail;
  r.message = fmt::format(
      "{} random K^m signals: largest V increase {:.2e} V0 (tolerance {:.0e}), V(t_end)/V0 <= "
      "{:.2e}, slowest decay rate "
      "{:.3g} 1/s. A1 broken (contact 0 closed from t = {:.3g} s): decay rate of V over the second "
      "half {:.3g} 1/s "
      "(V(t_end)/V0 = {:.3g}), velocity error |v|_M / |c|_K = {:.2e}, offset c with |K c - W "
      "lambda| / |K c| = {:.2e} "
      "(eq. 40{}): {}.",
      o.pairs, worst_increase, o.increase_tolerance, worst_ratio, best_rate, t_hold, held_rate,
      stall_ratio, v_over_e, residual,
      s.W().rows() == s.W().cols() ? "; trivially satisfied here since W is square and invertible"
                                   : "",
      contrast ? "V stalls"
               : "no clear stall within the horizon (decay not an order of magnitude slower)");
  return r;
}

}  // namespace impactkit::proofs_checks
