#include "impactkit/analysis/periodic_orbit.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <sstream>

#include "impactkit/core/engine/master_simulation.hpp"

namespace impactkit::analysis {

namespace {

std::string vectorText(const Eigen::VectorXd& x) {
  std::ostringstream s;
  s.precision(17);
  s << '(';
  for (Eigen::Index i = 0; i < x.size(); ++i) s << (i ? ", " : "") << x(i);
  s << ')';
  return s.str();
}

std::string number(double v) {
  std::ostringstream s;
  s.precision(6);
  s << v;
  return s.str();
}

void positive(double v, const char* field) {
  if (!std::isfinite(v) || !(v > 0.0))
    throw laws::InputError(std::string("periodic.") + field, "must be a finite number > 0");
}

}  // namespace

void validatePeriodicOrbitOptions(const PeriodicOrbitOptions& o) {
  validatePoincareMapOptions(o.map);
  positive(o.tolerance, "tolerance");
  if (o.max_iterations < 1) throw laws::InputError("periodic.max_iterations", "must be >= 1");
  if (!std::isfinite(o.armijo) || !(o.armijo > 0.0) || !(o.armijo < 0.5))
    throw laws::InputError("periodic.armijo", "must be in (0, 0.5)");
  if (!std::isfinite(o.min_step_fraction) || !(o.min_step_fraction > 0.0) ||
      !(o.min_step_fraction <= 1.0))
    throw laws::InputError("periodic.min_step_fraction", "must be in (0, 1]");
  positive(o.grazing_gap_tolerance, "grazing_gap_tolerance");
  positive(o.grazing_velocity_tolerance, "grazing_velocity_tolerance");
  positive(o.real_tolerance, "real_tolerance");
  if (o.samples_per_period < 8 || o.samples_per_period > 1000000)
    throw laws::InputError("periodic.samples_per_period", "must be in [8, 1000000]");
}

Eigen::VectorXd stroboscopicTransient(const StroboscopicMap& map, const Eigen::VectorXd& x,
                                      int periods) {
  if (periods < 0) throw laws::InputError("periodic.transient", "must be >= 0 periods");
  if (x.size() != map.dimension())
    throw laws::InputError("periodic.x0", "has " + std::to_string(x.size()) +
                                              " entries, expected " +
                                              std::to_string(map.dimension()) + " (q, u)");
  if (periods == 0) return x;
  const int f = map.system().dofs();
  core::SimulationOptions o = map.options().tangent.simulation;
  const double t_end = periods * map.forcingPeriod();
  o.dt_output = t_end;
  const auto r =
      core::simulateMaster(map.system(), core::InitialState{x.head(f), x.tail(f)}, t_end, o);
  Eigen::VectorXd out(2 * f);
  out << r.final_state.q_m, r.final_state.u_m;
  return out;
}

std::vector<FloquetMultiplier> floquetMultipliers(const Eigen::MatrixXd& monodromy,
                                                  double real_tolerance) {
  const Eigen::EigenSolver<Eigen::MatrixXd> es(monodromy, false);
  if (es.info() != Eigen::Success)
    throw laws::NumericalError(
        "periodic: the eigenvalues of the monodromy matrix did not converge");
  std::vector<FloquetMultiplier> out;
  for (Eigen::Index i = 0; i < es.eigenvalues().size(); ++i) {
    FloquetMultiplier m;
    m.mu = es.eigenvalues()(i);
    m.modulus = std::abs(m.mu);
    m.argument = std::arg(m.mu);
    m.real = std::abs(m.mu.imag()) <= real_tolerance * std::max(1.0, m.modulus);
    if (m.real) {
      m.mu.imag(0.0);
      m.argument = m.mu.real() < 0.0 ? std::numbers::pi : 0.0;
    }
    m.outside = m.modulus > 1.0;
    m.where = !m.outside ? "inside"
              : m.real   ? (m.mu.real() > 0.0 ? "real > 1" : "real < -1")
                         : "complex pair";
    out.push_back(m);
  }
  std::stable_sort(out.begin(), out.end(), [](const auto& a, const auto& b) {
    return a.modulus != b.modulus ? a.modulus > b.modulus : a.mu.imag() > b.mu.imag();
  });
  return out;
}

void describeOrbit(const StroboscopicMap& map, const PeriodicOrbitOptions& options,
                   PeriodicOrbit& orbit) {
  const auto& sys = map.system();
  const int f = sys.dofs(), m = sys.contacts();
  const double period = map.mapTime();
  core::SimulationOptions so = map.options().tangent.simulation;
  so.dt_output = map.forcingPeriod() / options.samples_per_period;
  orbit.samples.clear();
  orbit.events.clear();
  core::RunHooks hooks;
  hooks.on_sample = [&](const core::Sample& s) {
    OrbitSample o;
    o.t = s.t;
    o.kind = s.kind == core::SampleKind::Grid ? 0 : s.kind == core::SampleKind::BeforeEvent ? 1 : 2;
    o.x.resize(2 * f);
    o.x << s.q_m, s.u_m;
    o.g = sys.gap(s.q_m, s.t);
    orbit.samples.push_back(std::move(o));
  };
  hooks.on_event = [&](const core::Event& e) {
    orbit.events.push_back(OrbitEvent{e.t, e.contact, e.kind, e.gamma_minus, e.gamma_plus});
  };
  (void)core::simulateMaster(sys, core::InitialState{orbit.x0.head(f), orbit.x0.tail(f)}, period,
                             so, hooks);
  const double inf = std::numeric_limits<double>::infinity();
  orbit.min_gap = Eigen::VectorXd::Constant(m, inf);
  orbit.min_gap_time = Eigen::VectorXd::Zero(m);
  orbit.min_flight_gap = Eigen::VectorXd::Constant(m, inf);
  orbit.impacts_per_contact.assign(static_cast<std::size_t>(m), 0);
  orbit.gap_scale = 0.0;
  orbit.velocity_scale = 0.0;
  for (const auto& s : orbit.samples) {
    orbit.gap_scale = std::max(orbit.gap_scale, s.g.cwiseAbs().maxCoeff());
    const Eigen::VectorXd gamma = sys.constraintVelocity(s.x.tail(f), s.t);
    orbit.velocity_scale = std::max(orbit.velocity_scale, gamma.cwiseAbs().maxCoeff());
    for (int i = 0; i < m; ++i)
      if (s.g(i) < orbit.min_gap(i)) {
        orbit.min_gap(i) = s.g(i);
        orbit.min_gap_time(i) = s.t;
      }
  }
  for (const auto& e : orbit.events)
    if (e.kind == core::EventKind::Impact) ++orbit.impacts_per_contact[e.contact];
  // Interior minima of the flights: three consecutive grid samples with no event between them,
  // refined by the parabola through them.
  const auto& S = orbit.samples;
  for (std::size_t k = 1; k + 1 < S.size(); ++k) {
    if (S[k - 1].kind != 0 || S[k].kind != 0 || S[k + 1].kind != 0) continue;
    for (int i = 0; i < m; ++i) {
      const double a = S[k - 1].g(i), b = S[k].g(i), c = S[k + 1].g(i);
      if (!(b < a && b <= c)) continue;
      const double h = S[k + 1].t - S[k].t, curv = a - 2.0 * b + c;
      double gmin = b, tmin = S[k].t;
      if (curv > 0.0 && std::abs(S[k].t - S[k - 1].t - h) <= 1e-9 * h) {
        const double s = 0.5 * (a - c) / curv;  // in units of h, |s| <= 1/2
        gmin = b - 0.125 * (a - c) * (a - c) / curv;
        tmin = S[k].t + s * h;
      }
      if (gmin < orbit.min_flight_gap(i)) orbit.min_flight_gap(i) = gmin;
      if (gmin < orbit.min_gap(i)) {
        orbit.min_gap(i) = gmin;
        orbit.min_gap_time(i) = tmin;
      }
    }
  }
  for (int i = 0; i < m; ++i)
    if (orbit.impacts_per_contact[static_cast<std::size_t>(i)] > 0) orbit.min_gap(i) = 0.0;
}

PeriodicOrbit findPeriodicOrbit(const StroboscopicMap& map, const Eigen::VectorXd& guess,
                                const PeriodicOrbitOptions& options) {
  validatePeriodicOrbitOptions(options);
  if (guess.size() != map.dimension() || !guess.allFinite())
    throw laws::InputError(
        "periodic.x0", "must have " + std::to_string(map.dimension()) + " finite entries (q, u)");
  const Eigen::Index n = map.dimension();
  const Eigen::MatrixXd I = Eigen::MatrixXd::Identity(n, n);
  std::vector<NewtonIterate> history;
  Eigen::VectorXd x = guess;
  bool converged = false;
  const std::string where = "periodic (k = " + std::to_string(map.options().period_multiple) +
                            ", T = " + number(map.forcingPeriod()) + " s): ";
  auto push = [&](const NewtonIterate& rec) {
    history.push_back(rec);
    if (options.on_iterate && !options.on_iterate(rec))
      throw PeriodicOrbitError(PeriodicFailure::Interrupted,
                               where + "interrupted after iteration " +
                                   std::to_string(rec.iteration) + "; last iterate " +
                                   vectorText(x) + ", residual " + number(rec.residual),
                               x, rec.residual, history);
  };
  for (int it = 0;; ++it) {
    core::FundamentalMatrixResult r = map.evaluate(x);
    const Eigen::VectorXd F = r.x1 - x;
    const double res = F.lpNorm<Eigen::Infinity>();
    NewtonIterate record{it, res, 0.0, 0.0};
    if (!std::isfinite(res))
      throw PeriodicOrbitError(PeriodicFailure::NewtonFailed,
                               where + "the map is not finite at " + vectorText(x), x, res,
                               history);
    if (converged) {
      history.push_back(record);
      PeriodicOrbit orbit;
      orbit.x0 = x;
      orbit.forcing_period = map.forcingPeriod();
      orbit.period_multiple = map.options().period_multiple;
      orbit.period = map.mapTime();
      orbit.residual = res;
      orbit.history = history;
      orbit.monodromy = r.Phi;
      const std::string tail = "; orbit state " + vectorText(x) + ", residual " + number(res);
      if (r.flags & core::kTangentGrazing)
        throw PeriodicOrbitError(PeriodicFailure::Grazing,
                                 where + "the orbit grazes (" + core::tangentFlagNames(r.flags) +
                                     " at an event of the period)" + tail,
                                 x, res, history);
      if (!r.differentiable())
        throw PeriodicOrbitError(PeriodicFailure::NotDifferentiable,
                                 where + "the orbit's map is not differentiable (" +
                                     core::tangentFlagNames(r.flags) + ")" + tail,
                                 x, res, history);
      describeOrbit(map, options, orbit);
      for (const auto& e : orbit.events)
        if (e.kind == core::EventKind::Impact &&
            std::abs(e.gamma_minus) <= options.grazing_velocity_tolerance * orbit.velocity_scale)
          throw PeriodicOrbitError(
              PeriodicFailure::Grazing,
              where + "the orbit grazes: contact " + std::to_string(e.contact) +
                  " impacts at t = " + number(e.t) + " s with gamma- = " + number(e.gamma_minus) +
                  " (velocity scale " + number(orbit.velocity_scale) + ")" + tail,
              x, res, history);
      for (Eigen::Index i = 0; i < orbit.min_flight_gap.size(); ++i)
        if (orbit.min_flight_gap(i) <= options.grazing_gap_tolerance * orbit.gap_scale)
          throw PeriodicOrbitError(PeriodicFailure::Grazing,
                                   where + "the orbit grazes: a flight of contact " +
                                       std::to_string(i) + " reaches the gap " +
                                       number(orbit.min_flight_gap(i)) + " (gap scale " +
                                       number(orbit.gap_scale) + ") without impacting" + tail,
                                   x, res, history);
      orbit.multipliers = floquetMultipliers(r.Phi, options.real_tolerance);
      orbit.stable = std::all_of(orbit.multipliers.begin(), orbit.multipliers.end(),
                                 [](const auto& mu) { return mu.modulus < 1.0; });
      return orbit;
    }
    if (it >= options.max_iterations) {
      history.push_back(record);
      throw PeriodicOrbitError(
          PeriodicFailure::NewtonFailed,
          where + "Newton did not converge in " + std::to_string(options.max_iterations) +
              " iterations; last iterate " + vectorText(x) + ", residual " + number(res),
          x, res, history);
    }
    const Eigen::FullPivLU<Eigen::MatrixXd> lu(r.Phi - I);
    if (!lu.isInvertible()) {
      history.push_back(record);
      throw PeriodicOrbitError(PeriodicFailure::SingularJacobian,
                               where + "DP_k - I is singular (a multiplier at +1: a fold?) at " +
                                   vectorText(x) + ", residual " + number(res),
                               x, res, history);
    }
    const Eigen::VectorXd dx = -lu.solve(F);
    const double step = dx.lpNorm<Eigen::Infinity>();
    record.step = step;
    const double scale = std::max(1.0, x.lpNorm<Eigen::Infinity>());
    if (step <= options.tolerance * scale) {  // at round-off: take it without a test
      record.lambda = 1.0;
      push(record);
      x += dx;
      converged = true;
      continue;
    }
    const double phi0 = F.squaredNorm();
    double lambda = 1.0;
    bool accepted = false;
    for (; lambda >= options.min_step_fraction; lambda *= 0.5) {
      const Eigen::VectorXd xt = x + lambda * dx;
      double phi = std::numeric_limits<double>::infinity();
      try {
        phi = (map(xt) - xt).squaredNorm();
      } catch (const laws::NumericalError&) {  // the trial run failed: a shorter step
      }
      if (std::isfinite(phi) && phi <= (1.0 - 2.0 * options.armijo * lambda) * phi0) {
        accepted = true;
        break;
      }
    }
    record.lambda = accepted ? lambda : 0.0;
    push(record);
    if (!accepted)
      throw PeriodicOrbitError(PeriodicFailure::NewtonFailed,
                               where +
                                   "the line search found no decrease of |F|^2 down to lambda = " +
                                   number(options.min_step_fraction) + "; last iterate " +
                                   vectorText(x) + ", residual " + number(res),
                               x, res, history);
    x += lambda * dx;
  }
}

}  // namespace impactkit::analysis
