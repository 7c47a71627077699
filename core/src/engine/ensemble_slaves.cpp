// EnsembleSlaves (ensemble_slaves.hpp): N slaves against one master log, segment by segment.
// The plan (constructor) merges the log instants, the master's event instants, the requested
// instants and t_end, propagates the master through them once and computes the free-flow
// transition of every segment in which no clutch is on (shared, read-only). run() applies the
// plan to a block of columns: free segments as one product with the 2f x N block, log instants
// as one impact per column on the instant's closed set (the set, law and Zeno cut prepared once
// per instant), clutch segments per column with the per-trial exact path (ExactIntegrator on the
// column's stuck set, the same root functions as the engine's slave). The slave semantics are
// the engine's (event_resolution.cpp: applyLogEntries, resolveSlaveClutches); docs/simulation.md,
// "Observer ensembles".

#include "impactkit/core/engine/ensemble_slaves.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>

#include "impactkit/core/engine/master_simulation.hpp"
#include "impactkit/core/integrators/exact_integrator.hpp"
#include "impactkit/core/integrators/mode_flow.hpp"
#include "impactkit/core/model/contact_forces.hpp"
#include "impactkit/laws/batched_impact.hpp"
#include "impactkit/laws/impact_law.hpp"

namespace impactkit::core {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kEps = std::numeric_limits<double>::epsilon();

std::string timeText(double t) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.17g", t);
  return buf;
}

// One mode (stuck set) of the slave or of the master: its exact flow and the engine's sampled
// form of it (sample step h, e^{A h}).
struct ModeData {
  ModeData(const LinearLagrangianSystem& sys, const std::vector<bool>& stuck, double max_step)
      : flow(sys, laws::ContactSet::fromMask(stuck)),
        lin(LinearMode::make(flow.generator(), max_step)) {}
  ModeFlow flow;
  LinearMode lin;
};

using ModeCache = std::map<std::vector<bool>, std::unique_ptr<ModeData>>;

const ModeData& modeOf(ModeCache& cache, const LinearLagrangianSystem& sys,
                       const std::vector<bool>& stuck, double max_step) {
  auto it = cache.find(stuck);
  if (it == cache.end())
    it = cache.emplace(stuck, std::make_unique<ModeData>(sys, stuck, max_step)).first;
  return *it->second;
}

// Taylor coefficients K_k = A^k z / k! of e^{A tau} z for |tau| <= h (rho(A) h <= pi/4), as in
// ExactIntegrator::expand.
struct Taylor {
  Eigen::MatrixXd K;
  int terms = 0;
  void expand(const Eigen::MatrixXd& A, const Eigen::VectorXd& z, double h) {
    constexpr int kMax = 40;
    K.resize(z.size(), kMax);
    K.col(0) = z;
    double largest = z.cwiseAbs().maxCoeff();
    double hk = 1.0;
    terms = 1;
    for (int k = 1; k < kMax; ++k) {
      K.col(k).noalias() = A * K.col(k - 1);
      K.col(k) /= static_cast<double>(k);
      hk *= h;
      terms = k + 1;
      const double size = K.col(k).cwiseAbs().maxCoeff() * hk;
      largest = std::max(largest, size);
      if (k >= 3 && size <= 0.25 * kEps * largest) break;
    }
  }
  void at(double tau, Eigen::VectorXd& z) const {
    z = K.col(terms - 1);
    for (int k = terms - 2; k >= 0; --k) {
      z *= tau;
      z += K.col(k);
    }
  }
};

// The two block kernels of a run, column by column in a fixed order (a column's numbers do not
// depend on the block), with fixed-size Eigen types for the small state sizes:
//  flowBlock: Y = T X + p (a free segment) and V_j = e_j^T H e_j, e_j = x_m - y_j;
//  energyBlock: V_j of X against x_m.
template <int NX>
void flowBlockFixed(const Eigen::MatrixXd& T, const Eigen::VectorXd& p, const Eigen::VectorXd& xm,
                    const Eigen::MatrixXd& H, const Eigen::MatrixXd& X, Eigen::MatrixXd& Y,
                    double* V) {
  using Mat = Eigen::Matrix<double, NX, NX>;
  using Vec = Eigen::Matrix<double, NX, 1>;
  const Mat Tf = T, Hf = H;
  const Vec pf = p, xmf = xm;
  const Eigen::Index N = X.cols();
  for (Eigen::Index j = 0; j < N; ++j) {
    const Vec y = Tf * Eigen::Map<const Vec>(X.col(j).data()) + pf;
    Eigen::Map<Vec>(Y.col(j).data()) = y;
    const Vec e = xmf - y;
    V[j] = e.dot(Hf * e);
  }
}

template <int NX>
void energyBlockFixed(const Eigen::VectorXd& xm, const Eigen::MatrixXd& H, const Eigen::MatrixXd& X,
                      double* V) {
  using Mat = Eigen::Matrix<double, NX, NX>;
  using Vec = Eigen::Matrix<double, NX, 1>;
  const Mat Hf = H;
  const Vec xmf = xm;
  const Eigen::Index N = X.cols();
  for (Eigen::Index j = 0; j < N; ++j) {
    const Vec e = xmf - Eigen::Map<const Vec>(X.col(j).data());
    V[j] = e.dot(Hf * e);
  }
}

void flowBlock(const Eigen::MatrixXd& T, const Eigen::VectorXd& p, const Eigen::VectorXd& xm,
               const Eigen::MatrixXd& H, const Eigen::MatrixXd& X, Eigen::MatrixXd& Y, double* V) {
  switch (X.rows()) {
    case 2:
      return flowBlockFixed<2>(T, p, xm, H, X, Y, V);
    case 4:
      return flowBlockFixed<4>(T, p, xm, H, X, Y, V);
    case 6:
      return flowBlockFixed<6>(T, p, xm, H, X, Y, V);
    case 8:
      return flowBlockFixed<8>(T, p, xm, H, X, Y, V);
    default:
      break;
  }
  Eigen::VectorXd y(X.rows()), e(X.rows()), He(X.rows());
  for (Eigen::Index j = 0; j < X.cols(); ++j) {
    y.noalias() = T.lazyProduct(X.col(j));
    y += p;
    Y.col(j) = y;
    e = xm - y;
    He.noalias() = H.lazyProduct(e);
    V[j] = e.dot(He);
  }
}

void energyBlock(const Eigen::VectorXd& xm, const Eigen::MatrixXd& H, const Eigen::MatrixXd& X,
                 double* V) {
  switch (X.rows()) {
    case 2:
      return energyBlockFixed<2>(xm, H, X, V);
    case 4:
      return energyBlockFixed<4>(xm, H, X, V);
    case 6:
      return energyBlockFixed<6>(xm, H, X, V);
    case 8:
      return energyBlockFixed<8>(xm, H, X, V);
    default:
      break;
  }
  Eigen::VectorXd e(X.rows()), He(X.rows());
  for (Eigen::Index j = 0; j < X.cols(); ++j) {
    e = xm - X.col(j);
    He.noalias() = H.lazyProduct(e);
    V[j] = e.dot(He);
  }
}

}  // namespace

double EnsembleSlaveResult::rate() const {
  const auto& fit = fit_late.n >= 10 ? fit_late : fit_all;
  return fit.n >= 10 ? -fit.slope() : kNaN;
}

EnsembleMaster recordEnsembleMaster(const LinearLagrangianSystem& system,
                                    const InitialState& master, double t_end,
                                    const SimulationOptions& options) {
  EnsembleMaster out;
  SimulationOptions o = options;
  o.dt_output = t_end;  // only t = 0 and t_end on the grid: the knots are the event samples
  o.extra_output_times.clear();
  RunHooks hooks;
  hooks.on_sample = [&](const Sample& s) {
    const bool first = s.kind == SampleKind::Grid && out.knots.empty();
    if (!first && s.kind != SampleKind::AfterEvent) return;
    out.knots.push_back({s.t, s.q_m, s.u_m});
  };
  SimulationResult r = simulateMaster(system, master, t_end, o, hooks);
  out.log = std::move(r.log);
  return out;
}

// ---------------------------------------------------------------------------------------------
// The plan

struct EnsembleSlaves::Plan {
  const LinearLagrangianSystem* sys = nullptr;
  int f = 0, m = 0, nx = 0, n = 0;  // dofs, contacts, 2f, augmented size
  double t_end = 0.0;
  EnsembleOptions opt;
  double max_step = 0.0;
  laws::ImpactLaw law;  // the slave's law
  std::vector<Event> events;
  Eigen::MatrixXd H;  // V = e^T H e, H = blockdiag(K, M) / 2

  // What happens at one instant of the log (shared by every column).
  struct LogStep {
    std::size_t first = 0, last = 0;
    std::vector<bool> chi;    // chi_i = 1: the clutches on before it, and its contacts
    laws::ContactSet Js;      // the closed set {i: chi_i = 1}
    bool impact = false;      // an Impact entry (a Close with gamma_s,i < 0 is per column)
    std::vector<int> closes;  // contacts closing here
    laws::ImpactLaw law;      // the slave law with the Zeno cut (restitution 0) applied
    std::vector<bool> clutch_after;
    double t = 0.0;
    // The batched kernel for |J| <= 2 (prepared once per instant) and what it needs.
    std::optional<laws::BatchedImpact> batched;
    Eigen::MatrixXd WJt, MinvWJ;  // W_J^T (k x f), M^-1 W_J (f x k)
    Eigen::VectorXd rdotJ;        // r'_J(t)
    std::vector<int> close_rows;  // the rows of the closing contacts in J
  };
  struct Instant {
    double t = 0.0;
    int req_first = 0, req_last = 0;  // requested instants here
    int log_step = -1;                // index into log_steps
    // the segment from the previous instant to this one
    std::vector<bool> clutch;  // the clutches on during the segment
    bool clutch_on = false;
    Eigen::MatrixXd Txx;  // free segments: x(t) = Txx x(t_a) + p
    Eigen::VectorXd p;
    std::vector<bool> master_stuck;  // the master's mode during the segment
    Eigen::VectorXd xm_left, xm_right;
  };
  std::vector<LogStep> log_steps;
  int initial_step = -1;  // entries at t <= 0
  int req_at_zero = 0;    // requested instants at t = 0: [0, req_at_zero)
  std::vector<Instant> instants;
  std::vector<double> log_instants;
  Eigen::VectorXd xm0;
  ModeCache master_modes;  // built here, read-only in run()
  std::unique_ptr<ModeData> free_mode;

  [[nodiscard]] const ModeData& masterMode(const std::vector<bool>& stuck) const {
    return *master_modes.at(stuck);
  }
};

EnsembleSlaves::~EnsembleSlaves() = default;
EnsembleSlaves::EnsembleSlaves(EnsembleSlaves&&) noexcept = default;
EnsembleSlaves& EnsembleSlaves::operator=(EnsembleSlaves&&) noexcept = default;

const std::vector<double>& EnsembleSlaves::logInstants() const {
  return plan_->log_instants;
}
std::size_t EnsembleSlaves::segments() const {
  return plan_->instants.size();
}
double EnsembleSlaves::tEnd() const {
  return plan_->t_end;
}

EnsembleSlaves::EnsembleSlaves(const LinearLagrangianSystem& system, const EnsembleMaster& master,
                               const EventLog& log, double t_end, EnsembleOptions options) {
  auto P = std::make_unique<Plan>();
  P->sys = &system;
  P->f = system.dofs();
  P->m = system.contacts();
  P->nx = 2 * P->f;
  if (!std::isfinite(t_end) || !(t_end > 0.0))
    throw std::invalid_argument("ensemble: t_end must be finite and > 0");
  P->t_end = t_end;
  validateSimulationOptions(options.simulation);
  if (options.simulation.integrator.kind == IntegratorKind::TimeStep)
    throw std::invalid_argument(
        "ensemble: the time stepper has no event-driven slave to agree with (use exact or cvode "
        "for the per-trial reference)");
  if (!(options.sync_tolerance > 0.0) || !std::isfinite(options.sync_tolerance))
    throw std::invalid_argument("ensemble: sync_tolerance must be > 0");
  if (log.contacts() != P->m)
    throw std::invalid_argument("ensemble: the event log has " + std::to_string(log.contacts()) +
                                " contacts, the system " + std::to_string(P->m));
  if (master.log.contacts() != P->m)
    throw std::invalid_argument("ensemble: the master's log has the wrong number of contacts");
  const auto& req = options.requested_times;
  for (std::size_t k = 0; k < req.size(); ++k) {
    if (!std::isfinite(req[k]) || req[k] < 0.0 || req[k] > t_end)
      throw std::invalid_argument("ensemble: requested instant " + timeText(req[k]) +
                                  " outside [0, t_end]");
    if (k > 0 && !(req[k - 1] < req[k]))
      throw std::invalid_argument("ensemble: requested instants must be strictly increasing");
  }
  if (master.knots.empty() || master.knots.front().t != 0.0)
    throw std::invalid_argument("ensemble: the master's first knot must be at t = 0");
  for (const auto& k : master.knots) {
    if (k.q.size() != P->f || k.u.size() != P->f)
      throw std::invalid_argument("ensemble: a master knot has the wrong size");
  }
  P->max_step = options.simulation.integrator.max_step > 0.0
                    ? options.simulation.integrator.max_step
                    : automaticMaxStep(system);
  P->law = system.impactLaw();
  if (options.slave.law) P->law.kind = *options.slave.law;
  P->opt = std::move(options);
  const auto& reqs = P->opt.requested_times;
  P->events = log.events();
  if (!P->events.empty() && P->events.front().t < 0.0)
    throw std::invalid_argument("event log: events before t = 0");
  P->H = Eigen::MatrixXd::Zero(P->nx, P->nx);
  P->H.topLeftCorner(P->f, P->f) = 0.5 * system.K();
  P->H.bottomRightCorner(P->f, P->f) = 0.5 * system.M();
  const std::vector<bool> none(static_cast<std::size_t>(P->m), false);
  P->free_mode = std::make_unique<ModeData>(system, none, P->max_step);
  P->n = P->free_mode->flow.augmentedSize();

  // Log steps: one per distinct instant of the log in [0, t_end] (t <= 0 together).
  std::vector<bool> clutch = none;
  auto makeStep = [&](std::size_t first, std::size_t last) {
    Plan::LogStep s;
    s.first = first;
    s.last = last;
    s.chi = clutch;
    s.law = P->law;
    for (std::size_t k = first; k < last; ++k) {
      const Event& e = P->events[k];
      s.chi[static_cast<std::size_t>(e.contact)] = true;
      if (e.kind == EventKind::Impact) s.impact = true;
      if (e.kind == EventKind::Close) s.closes.push_back(e.contact);
      if (e.kind == EventKind::Accumulation) s.law.restitution(e.contact) = 0.0;
    }
    for (std::size_t k = first; k < last; ++k) {
      const auto c = static_cast<std::size_t>(P->events[k].contact);
      if (P->events[k].kind == EventKind::Close) clutch[c] = true;
      if (P->events[k].kind == EventKind::Open) clutch[c] = false;
    }
    s.clutch_after = clutch;
    s.Js = laws::ContactSet::fromMask(s.chi);
    s.t = P->events[first].t < 0.0 ? 0.0 : P->events[first].t;
    if (laws::BatchedImpact::supports(s.Js)) {
      s.batched.emplace(s.law, system.delassus(), s.Js);
      const int k = s.Js.size();
      s.WJt.resize(k, P->f);
      s.MinvWJ.resize(P->f, k);
      const Eigen::VectorXd rdot = system.constraintVelocity(Eigen::VectorXd::Zero(P->f), s.t);
      s.rdotJ.resize(k);
      for (int a = 0; a < k; ++a) {
        s.WJt.row(a) = system.W().col(s.Js[a]).transpose();
        s.MinvWJ.col(a) = system.massInverseW().col(s.Js[a]);
        s.rdotJ(a) = rdot(s.Js[a]);
      }
      for (int c : s.closes) {
        for (int a = 0; a < k; ++a) {
          if (s.Js[a] == c) s.close_rows.push_back(a);
        }
      }
    }
    P->log_steps.push_back(std::move(s));
    return static_cast<int>(P->log_steps.size()) - 1;
  };
  std::size_t e = 0;
  const auto& ev = P->events;
  while (e < ev.size() && ev[e].t <= 0.0) ++e;
  if (e > 0) P->initial_step = makeStep(0, e);
  std::vector<bool> clutch_at_zero = clutch;

  // The instants after 0: log instants, master knots, requested instants, t_end.
  std::vector<double> times;
  for (std::size_t k = e; k < ev.size() && ev[k].t <= t_end; ++k) times.push_back(ev[k].t);
  for (const auto& k : master.knots) {
    if (k.t > 0.0 && k.t <= t_end) times.push_back(k.t);
  }
  for (double t : reqs) {
    if (t > 0.0) times.push_back(t);
  }
  times.push_back(t_end);
  std::sort(times.begin(), times.end());
  times.erase(std::unique(times.begin(), times.end()), times.end());

  std::size_t r = 0;
  while (r < reqs.size() && reqs[r] <= 0.0) ++r;
  P->req_at_zero = static_cast<int>(r);
  std::size_t knot = 1;
  clutch = clutch_at_zero;
  // The master: its state right after t = 0 and its mode (closed set after t) from its own log.
  auto masterStuckAfter = [&](double t) {
    std::vector<bool> s(static_cast<std::size_t>(P->m));
    for (int i = 0; i < P->m; ++i) s[static_cast<std::size_t>(i)] = master.log.closedAfter(i, t);
    return s;
  };
  Eigen::VectorXd xm(P->nx);
  xm << master.knots.front().q, master.knots.front().u;
  P->xm0 = xm;
  double t_prev = 0.0;
  std::vector<bool> mstuck = masterStuckAfter(0.0);
  for (double t : times) {
    Plan::Instant I;
    I.t = t;
    I.clutch = clutch;
    I.clutch_on = std::find(clutch.begin(), clutch.end(), true) != clutch.end();
    I.master_stuck = mstuck;
    const double dt = t - t_prev;
    if (!P->master_modes.count(mstuck))
      P->master_modes.emplace(mstuck, std::make_unique<ModeData>(system, mstuck, P->max_step));
    const ModeData& mm = *P->master_modes.at(mstuck);
    Eigen::MatrixXd T;
    if (!I.clutch_on || mstuck == none) {
      T = P->free_mode->flow.transition(dt);
      const Eigen::VectorXd h = P->free_mode->flow.augment(Eigen::VectorXd::Zero(P->f),
                                                           Eigen::VectorXd::Zero(P->f), t_prev);
      if (!I.clutch_on) {
        I.Txx = T.topLeftCorner(P->nx, P->nx);
        I.p = T.topRightCorner(P->nx, P->n - P->nx) * h.tail(P->n - P->nx);
      }
    }
    if (mstuck == none) {
      I.xm_left =
          (T * P->free_mode->flow.augment(xm.head(P->f), xm.tail(P->f), t_prev)).head(P->nx);
    } else {
      I.xm_left = (mm.flow.transition(dt) * mm.flow.augment(xm.head(P->f), xm.tail(P->f), t_prev))
                      .head(P->nx);
    }
    I.xm_right = I.xm_left;
    while (knot < master.knots.size() && master.knots[knot].t < t) ++knot;  // none skipped
    if (knot < master.knots.size() && master.knots[knot].t == t) {
      I.xm_right << master.knots[knot].q, master.knots[knot].u;
      ++knot;
    }
    I.req_first = static_cast<int>(r);
    while (r < reqs.size() && reqs[r] == t) ++r;
    I.req_last = static_cast<int>(r);
    if (e < ev.size() && ev[e].t == t) {
      std::size_t last = e;
      while (last < ev.size() && ev[last].t == t) ++last;
      I.log_step = makeStep(e, last);
      P->log_instants.push_back(t);
      e = last;
    }
    xm = I.xm_right;
    mstuck = masterStuckAfter(t);
    t_prev = t;
    P->instants.push_back(std::move(I));
  }
  plan_ = std::move(P);
}

// ---------------------------------------------------------------------------------------------
// A run over one block of columns

namespace {

struct Column {
  std::vector<bool> stuck;
  double v_scale = 0.0;
  bool failed = false;
  double V_prev = 0.0;  // V at the current time (right limit)
  double threshold = 0.0;
  bool violating = false;
  double last_cross = 0.0;
  // the hot counters (copied into the result at the end)
  SlaveReport report;
  double max_V_increase = 0.0, max_V_increase_t = 0.0;
};

}  // namespace

std::vector<EnsembleSlaveResult> EnsembleSlaves::run(
    const Eigen::Ref<const Eigen::MatrixXd>& x0) const {
  const Plan& P = *plan_;
  const LinearLagrangianSystem& sys = *P.sys;
  const int f = P.f, m = P.m, nx = P.nx;
  if (x0.rows() != nx)
    throw std::invalid_argument("ensemble: initial states need 2f = " + std::to_string(nx) +
                                " rows");
  const auto N = x0.cols();
  const auto& so = P.opt.simulation;
  std::vector<EnsembleSlaveResult> res(static_cast<std::size_t>(N));
  std::vector<Column> col(static_cast<std::size_t>(N));
  const auto nreq = P.opt.requested_times.size();
  for (auto& r : res) {
    r.V_at.assign(nreq, kNaN);
    if (P.opt.record_event_energy) {
      r.V_before_event.assign(P.log_instants.size(), kNaN);
      r.V_after_event.assign(P.log_instants.size(), kNaN);
    }
  }
  ModeCache slave_modes;  // this block's own
  Eigen::MatrixXd X = x0, Y(nx, N);
  std::vector<double> Vblock(static_cast<std::size_t>(N));
  laws::ImpactOutcome out;
  laws::ImpactWorkspace ws;
  Eigen::VectorXd xs(nx), work;
  std::vector<bool> clutch(static_cast<std::size_t>(m), false);

  Eigen::VectorXd e_work(nx), He_work(nx);
  auto energy = [&](const Eigen::VectorXd& xm, const Eigen::Ref<const Eigen::VectorXd>& x) {
    e_work = xm - x;
    He_work.noalias() = P.H * e_work;
    return e_work.dot(He_work);
  };
  // The master during a clutch segment, shared by the columns: z_m on the mode's sample grid
  // from t_a (e^{A h} steps), between samples its Taylor series.
  std::vector<Eigen::VectorXd> master_grid;
  Taylor master_taylor;
  Eigen::VectorXd zm_t;
  auto masterGrid = [&](const ModeData& mm, const Eigen::VectorXd& xm_a, double t_a, double t_b) {
    const double h = mm.lin.sample_step;
    const auto steps = static_cast<std::size_t>(std::ceil((t_b - t_a) / h)) + 1;
    master_grid.resize(steps);
    master_grid[0] = mm.flow.augment(xm_a.head(f), xm_a.tail(f), t_a);
    for (std::size_t k = 1; k < steps; ++k)
      master_grid[k].noalias() = mm.lin.transition * master_grid[k - 1];
  };
  auto masterAt = [&](const ModeData& mm, double t_a, double t) {
    const double h = mm.lin.sample_step;
    auto k = static_cast<std::size_t>(std::max(0.0, std::floor((t - t_a) / h)));
    k = std::min(k, master_grid.size() - 1);
    const double tau = t - (t_a + static_cast<double>(k) * h);
    master_taylor.expand(mm.flow.generator(), master_grid[k], std::max(tau, 1e-300));
    master_taylor.at(tau, zm_t);
    return Eigen::VectorXd(zm_t.head(nx));
  };
  auto fail = [&](Eigen::Index j, double t, const std::string& what) {
    auto& c = col[static_cast<std::size_t>(j)];
    if (c.failed) return;
    c.failed = true;
    res[static_cast<std::size_t>(j)].error = what + " (t = " + timeText(t) + ")";
  };
  // The crossing of V = threshold in [t_a, t_b] (V(t_a) > threshold >= V(t_b)) on the closed
  // form: sample with the modes' step, then bisect on the Taylor series to round-off.
  Taylor ts, tm;
  Eigen::VectorXd zs, zm, zs_b, zm_b, vpoly;
  Eigen::MatrixXd D, HD;
  auto crossing = [&](double threshold, double t_a, double t_b, const ModeData& ms,
                      const Eigen::Ref<const Eigen::VectorXd>& xs_a, const ModeData& mm,
                      const Eigen::VectorXd& xm_a) {
    zs = ms.flow.augment(xs_a.head(f), xs_a.tail(f), t_a);
    zm = mm.flow.augment(xm_a.head(f), xm_a.tail(f), t_a);
    const double h = std::min(ms.lin.sample_step, mm.lin.sample_step);
    double t = t_a;
    // V(tau) on the sub-interval as one scalar polynomial: e(tau) = sum_k D_k tau^k with D the
    // difference of the two Taylor series, V = sum_k tau^k sum_{a+b=k} D_a^T H D_b.
    auto V = [&](double tau) {
      double v = vpoly(static_cast<Eigen::Index>(vpoly.size()) - 1);
      for (auto k = static_cast<Eigen::Index>(vpoly.size()) - 2; k >= 0; --k)
        v = v * tau + vpoly(k);
      return v;
    };
    while (t < t_b) {
      const double step = std::min(h, t_b - t);
      ts.expand(ms.flow.generator(), zs, step);
      tm.expand(mm.flow.generator(), zm, step);
      const int T = std::max(ts.terms, tm.terms);
      D.setZero(nx, T);
      D.leftCols(tm.terms) = tm.K.topRows(nx).leftCols(tm.terms);
      D.leftCols(ts.terms) -= ts.K.topRows(nx).leftCols(ts.terms);
      HD.noalias() = P.H * D;
      vpoly.setZero(2 * T - 1);
      for (int a = 0; a < T; ++a) {
        for (int b = 0; b < T; ++b) vpoly(a + b) += D.col(a).dot(HD.col(b));
      }
      if (V(step) <= threshold || t + step >= t_b) {
        double lo = 0.0, hi = step;
        if (V(hi) > threshold) return t_b;  // round-off against the end value: the end
        while (hi - lo > 2.0 * kEps * std::max(1.0, t + hi)) {
          const double mid = 0.5 * (lo + hi);
          (V(mid) > threshold ? lo : hi) = mid;
        }
        return t + hi;
      }
      ts.at(step, zs_b);
      tm.at(step, zm_b);
      zs = zs_b;
      zm = zm_b;
      t += step;
    }
    return t_b;
  };
  // V went from V_prev (right limit at t_a) to V_b at t_b by a smooth flow.
  auto flowed = [&](Eigen::Index j, double t_a, double t_b, double V_b, const ModeData& ms,
                    const Eigen::Ref<const Eigen::VectorXd>& xs_a, const ModeData& mm,
                    const Eigen::VectorXd& xm_a) {
    auto& c = col[static_cast<std::size_t>(j)];
    if (!std::isfinite(V_b)) throw SimulationError("V (eq. 47) is not finite");
    if (V_b - c.V_prev > c.max_V_increase) {
      c.max_V_increase = V_b - c.V_prev;
      c.max_V_increase_t = t_b;
    }
    if (c.violating && V_b <= c.threshold) {
      c.last_cross = crossing(c.threshold, t_a, t_b, ms, xs_a, mm, xm_a);
      c.violating = false;
    }
    c.V_prev = V_b;
  };
  // A jump of V at t (impact, projection, master event).
  auto jumped = [&](Eigen::Index j, double t, double V_after) {
    auto& c = col[static_cast<std::size_t>(j)];
    if (!std::isfinite(V_after)) throw SimulationError("V (eq. 47) is not finite");
    if (V_after - c.V_prev > c.max_V_increase) {
      c.max_V_increase = V_after - c.V_prev;
      c.max_V_increase_t = t;
    }
    if (V_after > c.threshold) c.violating = true;
    c.V_prev = V_after;
  };
  auto freeAcceleration = [&](const Eigen::VectorXd& q, const Eigen::VectorXd& u, double t) {
    Eigen::VectorXd F = sys.forcing().value(t) - sys.C() * u - sys.K() * q;
    return Eigen::VectorXd(sys.massFactor().solve(F));
  };
  // resolveSlaveClutches of the engine, for one column.
  auto resolveClutches = [&](Eigen::Index j, const std::vector<int>& released, double t) {
    auto& c = col[static_cast<std::size_t>(j)];
    const Eigen::VectorXd q_s = X.col(j).head(f);
    Eigen::VectorXd u_s = X.col(j).tail(f);
    const Eigen::VectorXd gamma_s = sys.constraintVelocity(u_s, t);
    const double scale = c.v_scale > 0.0 ? c.v_scale : 1.0;
    std::vector<int> Pc;
    for (int i = 0; i < m; ++i) {
      const auto ii = static_cast<std::size_t>(i);
      if (!clutch[ii]) continue;
      if (std::find(released.begin(), released.end(), i) != released.end()) continue;
      if (c.stuck[ii] || std::abs(gamma_s(i)) <= so.contact_velocity_tolerance * scale)
        Pc.push_back(i);
    }
    std::vector<bool> stuck(static_cast<std::size_t>(m), false);
    if (!Pc.empty()) {
      const laws::ContactSet Pset(Pc);
      (void)projectVelocities(sys, Pset, t, u_s);
      const ContactForceDecision d = decideClosedContacts(sys, Pset, freeAcceleration(q_s, u_s, t),
                                                          t, so.force_tolerance, so.lcp);
      for (int i : d.stuck) {
        const auto ii = static_cast<std::size_t>(i);
        stuck[ii] = true;
        if (!c.stuck[ii]) ++c.report.clutch_sticks;
      }
    }
    if (!released.empty()) {
      std::vector<int> R;
      for (int i : released) {
        if (clutch[static_cast<std::size_t>(i)]) R.push_back(i);
      }
      for (int i = 0; i < m; ++i) {
        if (stuck[static_cast<std::size_t>(i)]) R.push_back(i);
      }
      std::sort(R.begin(), R.end());
      R.erase(std::unique(R.begin(), R.end()), R.end());
      if (!R.empty()) (void)projectVelocities(sys, laws::ContactSet(R), t, u_s);
    }
    X.col(j).tail(f) = u_s;
    c.stuck = stuck;
  };
  // applyLogEntries of the engine, for one column (the instant's shared part in `s`).
  auto applyStep = [&](Eigen::Index j, const Plan::LogStep& s, double t) {
    auto& c = col[static_cast<std::size_t>(j)];
    const Eigen::VectorXd gamma_s = sys.constraintVelocity(X.col(j).tail(f), t);
    bool impact = s.impact;
    for (int i : s.closes) {
      if (gamma_s(i) < 0.0) impact = true;
    }
    const laws::ContactSet& Js = s.Js;
    if (impact && !Js.empty()) {
      double fastest = 0.0;
      for (int i : Js) fastest = std::max(fastest, std::abs(gamma_s(i)));
      c.v_scale = std::max(c.v_scale, fastest);
      laws::applyImpactLaw(s.law, sys.delassus(), gamma_s, Js, out, ws, so.lcp);
      X.col(j).tail(f) += sys.massInverseW() * out.Lambda;
      ++c.report.impacts;
      const double scale = c.v_scale > 0.0 ? c.v_scale : 1.0;
      for (int i : Js) {
        if (out.gamma_plus(i) < -P.opt.slave.inadmissible_tolerance * scale) {
          if (c.report.inadmissible_impacts == 0) c.report.first_inadmissible_t = t;
          ++c.report.inadmissible_impacts;
          c.report.worst_inadmissible_gamma =
              std::min(c.report.worst_inadmissible_gamma, out.gamma_plus(i));
        }
      }
    }
  };
  // After a log step: the clutches switch (Open also releases), then resolveSlaveClutches.
  auto afterStep = [&](Eigen::Index j, const Plan::LogStep& s, double t) {
    auto& c = col[static_cast<std::size_t>(j)];
    for (std::size_t k = s.first; k < s.last; ++k) {
      if (P.events[k].kind == EventKind::Open)
        c.stuck[static_cast<std::size_t>(P.events[k].contact)] = false;
    }
    resolveClutches(j, {}, t);
  };
  // The instant's impact for all columns in one pass (|J| <= 2): gamma_J of the column, the
  // kernel prepared once for the instant (laws::BatchedImpact), the velocity update.
  auto batchedStep = [&](const Plan::LogStep& s, double t) {
    const int k = s.Js.size();
    const double tol = P.opt.slave.inadmissible_tolerance;
    const laws::BatchedImpact& kernel = *s.batched;
    for (Eigen::Index j = 0; j < N; ++j) {
      auto& c = col[static_cast<std::size_t>(j)];
      if (c.failed) continue;
      double* u = X.col(j).data() + f;
      double g[2] = {0.0, 0.0}, L[2], gp[2];
      for (int a = 0; a < k; ++a) {
        double v = s.rdotJ(a);
        for (int i = 0; i < f; ++i) v += s.WJt(a, i) * u[i];
        g[a] = v;
      }
      bool impact = s.impact;
      for (int a : s.close_rows) impact = impact || g[a] < 0.0;
      if (!impact) continue;
      if (!std::isfinite(g[0]) || !std::isfinite(g[1])) {
        fail(j, t, "LCP data contain NaN or Inf (velocity vector)");
        continue;
      }
      kernel.column(g, L, gp);
      for (int a = 0; a < k; ++a) {
        for (int i = 0; i < f; ++i) u[i] += s.MinvWJ(i, a) * L[a];
      }
      c.v_scale = std::max(c.v_scale, std::max(std::abs(g[0]), std::abs(g[1])));
      ++c.report.impacts;
      const double scale = c.v_scale > 0.0 ? c.v_scale : 1.0;
      for (int a = 0; a < k; ++a) {
        if (gp[a] < -tol * scale) {
          if (c.report.inadmissible_impacts == 0) c.report.first_inadmissible_t = t;
          ++c.report.inadmissible_impacts;
          c.report.worst_inadmissible_gamma = std::min(c.report.worst_inadmissible_gamma, gp[a]);
        }
      }
    }
  };
  auto logStep = [&](const Plan::LogStep& s, double t) {
    if (s.batched && !P.opt.per_column_impacts) {
      batchedStep(s, t);
    } else {
      for (Eigen::Index j = 0; j < N; ++j) {
        if (col[static_cast<std::size_t>(j)].failed) continue;
        try {
          applyStep(j, s, t);
        } catch (const std::exception& ex) {
          fail(j, t, ex.what());
        }
      }
    }
    clutch = s.clutch_after;
    const bool any_on = std::find(clutch.begin(), clutch.end(), true) != clutch.end();
    for (Eigen::Index j = 0; j < N; ++j) {
      auto& c = col[static_cast<std::size_t>(j)];
      if (c.failed) continue;
      const bool any_stuck = std::find(c.stuck.begin(), c.stuck.end(), true) != c.stuck.end();
      if (!any_on && !any_stuck) continue;
      try {
        afterStep(j, s, t);
      } catch (const std::exception& ex) {
        fail(j, t, ex.what());
      }
    }
  };

  // t = 0
  const std::vector<bool> none(static_cast<std::size_t>(m), false);
  for (Eigen::Index j = 0; j < N; ++j) {
    auto& c = col[static_cast<std::size_t>(j)];
    c.stuck = none;
    c.v_scale = sys.constraintVelocity(X.col(j).tail(f), 0.0).cwiseAbs().maxCoeff();
  }
  if (P.initial_step >= 0) logStep(P.log_steps[static_cast<std::size_t>(P.initial_step)], 0.0);
  for (Eigen::Index j = 0; j < N; ++j) {
    auto& c = col[static_cast<std::size_t>(j)];
    auto& r = res[static_cast<std::size_t>(j)];
    const double V0 = energy(P.xm0, X.col(j));
    r.V0 = c.V_prev = V0;
    c.threshold = P.opt.sync_tolerance * V0;
    c.violating = V0 > c.threshold;
    if (!std::isfinite(V0))
      fail(j, 0.0, "V (eq. 47) is not finite (the initial states are too far apart)");
    for (int k = 0; k < P.req_at_zero; ++k) r.V_at[static_cast<std::size_t>(k)] = V0;
    if (P.req_at_zero > 0 && V0 > 0.0) r.fit_all.add(0.0, std::log(V0));
  }

  std::vector<int> dirs(static_cast<std::size_t>(m), -1);
  ExactIntegrator integ(nx, m);
  const ModeData* mm_prev = nullptr;
  double t_a = 0.0;
  Eigen::VectorXd xm_a = P.xm0;
  int log_index = 0;
  for (const Plan::Instant& I : P.instants) {
    const double t_b = I.t;
    const ModeData& mm = P.masterMode(I.master_stuck);
    mm_prev = &mm;
    if (!I.clutch_on) {
      // One product for all columns; the particular part is shared.
      flowBlock(I.Txx, I.p, I.xm_left, P.H, X, Y, Vblock.data());
      for (Eigen::Index j = 0; j < N; ++j) {
        if (col[static_cast<std::size_t>(j)].failed) continue;
        const double Vb = Vblock[static_cast<std::size_t>(j)];
        try {
          flowed(j, t_a, t_b, Vb, *P.free_mode, X.col(j), mm, xm_a);
        } catch (const std::exception& ex) {
          fail(j, t_b, ex.what());
        }
      }
      X.swap(Y);
    } else {
      // Clutches on: each column on its own stuck set, with the engine's clutch roots.
      masterGrid(mm, xm_a, t_a, t_b);
      for (Eigen::Index j = 0; j < N; ++j) {
        auto& c = col[static_cast<std::size_t>(j)];
        if (c.failed) continue;
        try {
          double t = t_a;
          Eigen::VectorXd xm_t = xm_a;
          for (int guard = 0;; ++guard) {
            if (guard > 100000) throw SimulationError("ensemble: clutch events do not end");
            const ModeData& ms = modeOf(slave_modes, sys, c.stuck, P.max_step);
            Eigen::MatrixXd R = Eigen::MatrixXd::Zero(m, P.n);
            const double scale = c.v_scale > 0.0 ? c.v_scale : 1.0;
            const double offset = 0.01 * so.contact_velocity_tolerance * scale;
            const laws::ContactSet& S = ms.flow.stuck();
            for (int i = 0; i < m; ++i) {
              const auto ii = static_cast<std::size_t>(i);
              if (c.stuck[ii]) {
                int a = 0;
                while (S[a] != i) ++a;
                R.row(i) = ms.flow.forceRows().row(a);
              } else if (clutch[ii]) {
                R.row(i) = ms.flow.velocityRows().row(i);
                R(i, nx) += offset;
              }
            }
            integ.setPhase(ms.lin, std::move(R));
            xs = X.col(j);
            integ.reinit(t, ms.flow.augment(xs.head(f), xs.tail(f), t));
            integ.setRootDirections(dirs);
            integ.setStopTime(t_b);
            double tret = t;
            Eigen::VectorXd y(nx);
            const auto status = integ.advance(t_b, tret, y);
            if (status != ExactIntegrator::Status::Root || tret >= t_b) {
              X.col(j) = y;
              const double Vb = energy(I.xm_left, X.col(j));
              flowed(j, t, t_b, Vb, ms, xs, mm, xm_t);
              break;
            }
            // A clutch root inside the segment: stick (gamma_s,i reached 0) or release.
            X.col(j) = y;
            const Eigen::VectorXd xm_r = masterAt(mm, t_a, tret);
            flowed(j, t, tret, energy(xm_r, X.col(j)), ms, xs, mm, xm_t);
            std::vector<int> released;
            const auto& found = integ.rootsFound();
            for (int i = 0; i < m; ++i) {
              if (found[static_cast<std::size_t>(i)] != 0 && c.stuck[static_cast<std::size_t>(i)])
                released.push_back(i);
            }
            resolveClutches(j, released, tret);
            jumped(j, tret, energy(xm_r, X.col(j)));
            t = tret;
            xm_t = xm_r;
          }
        } catch (const std::exception& ex) {
          fail(j, t_b, ex.what());
        }
      }
    }
    // At t_b: the log's entries, then the right limit.
    const bool jump = I.log_step >= 0 || I.xm_right != I.xm_left;
    if (I.log_step >= 0) {
      if (P.opt.record_event_energy) {
        for (Eigen::Index j = 0; j < N; ++j) {
          if (!col[static_cast<std::size_t>(j)].failed)
            res[static_cast<std::size_t>(j)].V_before_event[static_cast<std::size_t>(log_index)] =
                col[static_cast<std::size_t>(j)].V_prev;
        }
      }
      logStep(P.log_steps[static_cast<std::size_t>(I.log_step)], t_b);
    }
    if (jump) energyBlock(I.xm_right, P.H, X, Vblock.data());
    const bool record = I.req_last > I.req_first || (I.log_step >= 0 && P.opt.record_event_energy);
    for (Eigen::Index j = 0; j < N && (jump || record); ++j) {
      auto& c = col[static_cast<std::size_t>(j)];
      if (c.failed) continue;
      try {
        if (jump) jumped(j, t_b, Vblock[static_cast<std::size_t>(j)]);
      } catch (const std::exception& ex) {
        fail(j, t_b, ex.what());
        continue;
      }
      if (!record) continue;  // nothing of this instant goes into the result
      auto& r = res[static_cast<std::size_t>(j)];
      const double V = c.V_prev;
      for (int k = I.req_first; k < I.req_last; ++k) r.V_at[static_cast<std::size_t>(k)] = V;
      if (I.log_step >= 0 && P.opt.record_event_energy)
        r.V_after_event[static_cast<std::size_t>(log_index)] = V;
      if (I.req_last > I.req_first && V > P.opt.rate_floor * r.V0) {
        r.fit_all.add(t_b, std::log(V));
        if (t_b >= 0.5 * P.t_end) r.fit_late.add(t_b, std::log(V));
      }
    }
    if (I.log_step >= 0) ++log_index;
    t_a = t_b;
    xm_a = I.xm_right;
  }
  (void)mm_prev;
  for (Eigen::Index j = 0; j < N; ++j) {
    auto& c = col[static_cast<std::size_t>(j)];
    auto& r = res[static_cast<std::size_t>(j)];
    r.V_end = c.V_prev;
    r.report = c.report;
    r.max_V_increase = c.max_V_increase;
    r.max_V_increase_t = c.max_V_increase_t;
    r.sync_time = c.failed || c.violating ? kNaN : c.last_cross;
  }
  return res;
}

}  // namespace impactkit::core
