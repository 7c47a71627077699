#include "impactkit/analysis/observer_exponent.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "impactkit/core/engine/master_simulation.hpp"
#include "impactkit/laws/errors.hpp"

namespace impactkit::analysis {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

core::HarmonicSignal shifted(const core::HarmonicSignal& s, double a) {
  std::vector<core::Harmonic> terms = s.terms();
  for (auto& h : terms) h.phase = std::remainder(h.phase + h.omega * a, 2 * M_PI);
  return {s.dimension(), std::move(terms)};
}

/// |(q, u)|_E = sqrt(|u|_M^2 + |q|_K^2).
double energyNorm(const core::LinearLagrangianSystem& s, const Eigen::VectorXd& q,
                  const Eigen::VectorXd& u) {
  return std::sqrt(2.0 * s.incrementalEnergy(q, u));
}

struct GridState {
  double t;
  Eigen::VectorXd q, u;
  bool free;  // no master contact closed just after t
};

}  // namespace

void ObserverExponentOptions::check() const {
  if (!std::isfinite(transient) || transient < 0)
    throw laws::InputError("observer_exponent.transient",
                           fmt::format("{} must be finite and >= 0", transient));
  if (!std::isfinite(t_end) || t_end <= transient)
    throw laws::InputError(
        "t_end", fmt::format("{} must be finite and > the transient {}", t_end, transient));
  if (!std::isfinite(interval) || interval <= 0 || interval > t_end - transient)
    throw laws::InputError("observer_exponent.interval",
                           fmt::format("{} must be > 0 and at most the summed horizon {}", interval,
                                       t_end - transient));
  if (!(size > 0 && size <= 1e-2))
    throw laws::InputError("observer_exponent.size", fmt::format("{} must be in (0, 1e-2]", size));
  if (windows < 2)
    throw laws::InputError("observer_exponent.windows", fmt::format("{} must be >= 2", windows));
  if ((t_end - transient) / interval < windows)
    throw laws::InputError(
        "observer_exponent.windows",
        fmt::format("{} windows need at least as many intervals of {} s after the transient",
                    windows, interval));
}

core::SystemDescription shiftedInTime(const core::SystemDescription& d, double a) {
  core::SystemDescription s = d;
  s.forcing = shifted(d.forcing, a);
  s.gap_offset = shifted(d.gap_offset, a);
  return s;
}

ObserverExponentResult observerExponent(const core::LinearLagrangianSystem& system,
                                        const core::InitialState& master,
                                        const ObserverExponentOptions& o) {
  o.check();
  ObserverExponentResult r;
  const int f = system.dofs();
  const int m = system.contacts();
  // 1. The master, its states on the grid.
  core::SimulationOptions mo = o.simulation;
  mo.dt_output = o.interval;
  mo.extra_output_times.clear();
  std::vector<GridState> grid;
  core::RunHooks hooks;
  hooks.on_sample = [&](const core::Sample& s) {
    if (s.kind == core::SampleKind::Grid) grid.push_back({s.t, s.q_m, s.u_m, true});
  };
  const core::SimulationResult mr = core::simulateMaster(system, master, o.t_end, mo, hooks);
  r.master_events = mr.log.size();
  if (grid.size() < 2 || grid.back().t < o.t_end - 1e-9 * o.interval) {
    grid.push_back({o.t_end, mr.final_state.q_m, mr.final_state.u_m, true});
  }
  // Closed contacts just after each grid instant (one pass over the log).
  {
    std::vector<bool> closed(static_cast<std::size_t>(m), false);
    std::size_t e = 0;
    const auto& ev = mr.log.events();
    for (auto& g : grid) {
      while (e < ev.size() && ev[e].t <= g.t) {
        if (ev[e].kind == core::EventKind::Close)
          closed[static_cast<std::size_t>(ev[e].contact)] = true;
        if (ev[e].kind == core::EventKind::Open)
          closed[static_cast<std::size_t>(ev[e].contact)] = false;
        ++e;
      }
      g.free = std::none_of(closed.begin(), closed.end(), [](bool c) { return c; });
    }
  }
  double sq = 0.0;
  for (const auto& g : grid) sq += std::pow(energyNorm(system, g.q, g.u), 2);
  r.state_scale = std::sqrt(sq / static_cast<double>(grid.size()));
  if (!(r.state_scale > 0)) {
    throw laws::NumericalError(
        "observer exponent: the master's state is zero on the whole grid (no scale for the "
        "error)");
  }
  r.error_size = o.size * r.state_scale;
  const double delta = r.error_size;
  // 2. The renormalisation instants: grid instants with every master contact open, and t_end.
  std::vector<std::size_t> marks{0};
  for (std::size_t j = 1; j + 1 < grid.size(); ++j)
    if (grid[j].free) marks.push_back(j);
  marks.push_back(grid.size() - 1);
  // The initial direction: every component of (e, v) equal, normalised.
  const int W = o.windows;
  ObserverExponentProgress pr;
  if (o.resume != nullptr) {
    pr = *o.resume;
    const auto Wu = static_cast<std::size_t>(W);
    if (pr.next_segment > marks.size() - 1 || pr.e_hat.size() != 2 * f ||
        pr.window_sums.size() != Wu || pr.window_start.size() != Wu || pr.window_end.size() != Wu)
      throw laws::InputError("observer_exponent.resume",
                             "the checkpoint's observer progress does not fit this run");
  } else {
    pr.e_hat = Eigen::VectorXd::Ones(2 * f);
    pr.e_hat /= energyNorm(system, pr.e_hat.head(f), pr.e_hat.tail(f));
    pr.window_sums.assign(static_cast<std::size_t>(W), 0.0);
    pr.window_start.assign(static_cast<std::size_t>(W), kNaN);
    pr.window_end.assign(static_cast<std::size_t>(W), kNaN);
  }
  const double summed = o.t_end - o.transient;
  const auto& ev = mr.log.events();
  std::size_t first_event = 0;
  core::SimulationOptions so = o.simulation;
  so.extra_output_times.clear();
  if (o.on_checkpoint) o.on_checkpoint(pr);
  std::size_t since_checkpoint = 0;
  for (std::size_t s = pr.next_segment; s + 1 < marks.size(); ++s) {
    if (o.stop && o.stop->load()) {
      r.complete = false;
      if (o.on_checkpoint) o.on_checkpoint(pr);
      break;
    }
    const GridState& A = grid[marks[s]];
    const GridState& B = grid[marks[s + 1]];
    const double a = A.t, dt = B.t - A.t;
    pr.longest_segment = std::max(pr.longest_segment, dt);
    // The shifted system and log over (a, b].
    core::SystemDescription d = shiftedInTime(system.description(), a);
    d.master.reset();
    d.slave.reset();
    const core::LinearLagrangianSystem shifted_system(std::move(d));
    core::EventLog log(m);
    while (first_event < ev.size() && ev[first_event].t <= a) ++first_event;
    for (std::size_t e = first_event; e < ev.size() && ev[e].t <= B.t; ++e) {
      core::Event x = ev[e];
      x.t -= a;
      log.append(x);
    }
    core::InitialState slave{A.q - delta * pr.e_hat.head(f), A.u - delta * pr.e_hat.tail(f)};
    so.dt_output = dt;
    const core::SimulationResult sr =
        core::simulateSlave(shifted_system, log, slave, dt, so, o.slave);
    Eigen::VectorXd err(2 * f);
    err.head(f) = B.q - sr.final_state.q_s;
    err.tail(f) = B.u - sr.final_state.u_s;
    const double norm = energyNorm(system, err.head(f), err.tail(f));
    if (!(norm > 0) || !std::isfinite(norm)) {
      throw laws::NumericalError(fmt::format(
          "observer exponent: the error at t = {} is {} (not a positive finite size)", B.t, norm));
    }
    pr.e_hat = err / norm;
    const double growth = norm / delta;
    pr.smallest_growth = std::min(pr.smallest_growth, growth);
    if (a >= o.transient - 1e-9 * o.interval) {
      const double lg = std::log(growth);
      pr.total += lg;
      pr.summed_time += dt;
      ++pr.segments;
      const int w = std::min(W - 1, static_cast<int>((a - o.transient) / summed * W));
      const auto wu = static_cast<std::size_t>(w);
      if (std::isnan(pr.window_start[wu])) pr.window_start[wu] = a;
      pr.window_end[wu] = B.t;
      pr.window_sums[wu] += lg;
    }
    pr.next_segment = s + 1;
    if (o.on_progress) o.on_progress(s + 1, marks.size() - 1);
    if (o.on_checkpoint && o.checkpoint_every > 0 && ++since_checkpoint >= o.checkpoint_every &&
        s + 2 < marks.size()) {
      o.on_checkpoint(pr);
      since_checkpoint = 0;
    }
  }
  const double total = pr.total, summed_time = pr.summed_time;
  r.segments = pr.segments;
  r.longest_segment = pr.longest_segment;
  r.smallest_growth = pr.smallest_growth;
  r.window_start = pr.window_start;
  r.window_end = pr.window_end;
  const std::vector<double>& wsum = pr.window_sums;
  r.exponent = summed_time > 0 ? total / summed_time : kNaN;
  r.V_decay_rate = -2.0 * r.exponent;
  std::vector<double> x;
  for (int w = 0; w < W; ++w) {
    const auto wu = static_cast<std::size_t>(w);
    const double len = r.window_end[wu] - r.window_start[wu];
    r.windows.push_back(len > 0 ? wsum[wu] / len : kNaN);
    if (len > 0) x.push_back(r.windows.back());
  }
  r.uncertainty = kNaN;
  if (x.size() >= 2) {
    double mean = 0.0;
    for (double v : x) mean += v;
    mean /= static_cast<double>(x.size());
    double var = 0.0;
    for (double v : x) var += (v - mean) * (v - mean);
    var /= static_cast<double>(x.size() - 1);
    r.uncertainty = std::sqrt(var / static_cast<double>(x.size()));
  }
  return r;
}

}  // namespace impactkit::analysis
