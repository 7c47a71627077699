// Monte-Carlo trials of the double-mass observer (docs/benchmarks.md, "Observer ensembles"):
// one trial = one slave against the master's log over 200 s with V (eq. 47) against the
// master. Per-trial: simulateSlave with the exact flow or CVODE and V at every grid sample
// (dt_output = 0.01, as the Monte-Carlo does today); ensemble: EnsembleSlaves over N columns
// with V at the checkpoints and the envelope instants only. Counters: trials per second and ns
// per trial-event (a trial-event: one slave through one log instant). BM_EnsembleImpact: one
// m = 2 Poisson impact per slave inside the ensemble (a log of impacts on both contacts minus
// the same instants without impacts).

#include <benchmark/benchmark.h>

#include <ctime>
#include <memory>
#include <random>

#include "impactkit/core/engine/ensemble_slaves.hpp"
#include "impactkit/core/engine/master_simulation.hpp"
#include "impactkit/core/engine/slave_simulation.hpp"
#include "impactkit/core/examples/examples.hpp"
#include "impactkit/laws/batched_impact.hpp"

namespace {

using namespace impactkit;

constexpr double kTEnd = 200.0;

struct Setup {
  core::LinearLagrangianSystem sys{core::doubleMassExample()};
  core::EnsembleMaster master;
  std::vector<Eigen::VectorXd> q, u;  // master grid states, dt = 0.01
  std::vector<double> requested;
  Eigen::MatrixXd X0;
  Setup() {
    core::SimulationOptions exact;
    exact.integrator.kind = core::IntegratorKind::Exact;
    master = core::recordEnsembleMaster(sys, *sys.description().master, kTEnd, exact);
    core::RunHooks hooks;
    hooks.on_sample = [&](const core::Sample& s) {
      if (s.kind != core::SampleKind::Grid) return;
      q.push_back(s.q_m);
      u.push_back(s.u_m);
    };
    (void)core::simulateMaster(sys, *sys.description().master, kTEnd, exact, hooks);
    // The Monte-Carlo's checkpoints and its 101 envelope instants.
    for (double c : {1.0, 2.0, 5.0, 10.0, 20.0, 50.0, 100.0, 200.0}) requested.push_back(c);
    for (int k = 0; k <= 100; ++k) requested.push_back(kTEnd * k / 100.0);
    std::sort(requested.begin(), requested.end());
    requested.erase(std::unique(requested.begin(), requested.end()), requested.end());
    std::mt19937_64 rng(7);
    std::uniform_real_distribution<double> U(-0.5, 0.5);
    const auto& m = *sys.description().master;
    X0.resize(4, 10000);
    for (Eigen::Index j = 0; j < X0.cols(); ++j) {
      X0.col(j) << m.q0(0) + U(rng), m.q0(1) + U(rng), m.u0(0) + U(rng), m.u0(1) + U(rng);
    }
  }
};

Setup& setup() {
  static Setup s;
  return s;
}

void perTrial(benchmark::State& state, core::IntegratorKind kind) {
  Setup& s = setup();
  core::SimulationOptions opt;
  opt.integrator.kind = kind;
  opt.dt_output = 0.01;
  Eigen::VectorXd dq(2), du(2);
  double sink = 0.0;
  Eigen::Index j = 0;
  for (auto _ : state) {
    core::RunHooks hooks;
    hooks.on_sample = [&](const core::Sample& smp) {
      if (smp.kind != core::SampleKind::Grid) return;
      const auto k = static_cast<std::size_t>(std::llround(smp.t / 0.01));
      if (k >= s.q.size()) return;
      dq.noalias() = s.q[k] - smp.q_s;
      du.noalias() = s.u[k] - smp.u_s;
      sink += s.sys.incrementalEnergy(dq, du);
    };
    const core::InitialState init{s.X0.col(j).head(2), s.X0.col(j).tail(2)};
    j = (j + 1) % s.X0.cols();
    const auto r = core::simulateSlave(s.sys, s.master.log, init, kTEnd, opt, {}, hooks);
    benchmark::DoNotOptimize(r.final_state.q_s.data());
  }
  benchmark::DoNotOptimize(sink);
  const double trials = static_cast<double>(state.iterations());
  state.counters["trials_per_s"] = benchmark::Counter(trials, benchmark::Counter::kIsRate);
  state.counters["ns_per_trial_event"] =
      benchmark::Counter(trials * static_cast<double>(s.master.log.size()),
                         benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  state.counters["log_entries"] = static_cast<double>(s.master.log.size());
}

void BM_PerTrialExact(benchmark::State& state) {
  perTrial(state, core::IntegratorKind::Exact);
}
BENCHMARK(BM_PerTrialExact)->Unit(benchmark::kMillisecond);

void BM_PerTrialCvode(benchmark::State& state) {
  perTrial(state, core::IntegratorKind::Cvode);
}
BENCHMARK(BM_PerTrialCvode)->Unit(benchmark::kMillisecond);

void BM_Ensemble(benchmark::State& state) {
  Setup& s = setup();
  core::EnsembleOptions eo;
  eo.requested_times = s.requested;
  eo.simulation.integrator.kind = core::IntegratorKind::Exact;
  const core::EnsembleSlaves ens(s.sys, s.master, s.master.log, kTEnd, eo);
  const Eigen::Index N = state.range(0);
  const Eigen::MatrixXd X0 = s.X0.leftCols(N);
  for (auto _ : state) {
    auto r = ens.run(X0);
    benchmark::DoNotOptimize(r.data());
  }
  const double trials = static_cast<double>(state.iterations() * N);
  state.counters["trials_per_s"] = benchmark::Counter(trials, benchmark::Counter::kIsRate);
  state.counters["ns_per_trial_event"] =
      benchmark::Counter(trials * static_cast<double>(s.master.log.size()),
                         benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  state.counters["segments"] = static_cast<double>(ens.segments());
  state.counters["log_instants"] = static_cast<double>(ens.logInstants().size());
}
BENCHMARK(BM_Ensemble)->Arg(1)->Arg(100)->Arg(10000)->Unit(benchmark::kMillisecond);

// The plan's construction (master propagation, one e^{A dt} per segment): once per master.
void BM_EnsemblePlan(benchmark::State& state) {
  Setup& s = setup();
  core::EnsembleOptions eo;
  eo.requested_times = s.requested;
  for (auto _ : state) {
    const core::EnsembleSlaves ens(s.sys, s.master, s.master.log, kTEnd, eo);
    benchmark::DoNotOptimize(&ens);
  }
}
BENCHMARK(BM_EnsemblePlan)->Unit(benchmark::kMillisecond);

// One m = 2 Poisson impact per slave: K impacts on both contacts (chi = 1 on both) against the
// same instants as requested instants without a log; the difference per slave and impact.
void BM_EnsembleImpact(benchmark::State& state) {
  Setup& s = setup();
  constexpr int K = 200;
  const double T = 2.0;
  core::EventLog log(2), empty(2);
  std::vector<double> instants;
  for (int k = 1; k <= K; ++k) {
    const double t = T * k / (K + 1);
    instants.push_back(t);
    log.append({t, 0, core::EventKind::Impact, -1.0, 0.8});
    log.append({t, 1, core::EventKind::Impact, -1.0, 0.8});
  }
  core::EnsembleMaster m = s.master;  // master knots past T are ignored
  core::EnsembleOptions with, without;
  with.requested_times = {T};
  without.requested_times = instants;
  without.requested_times.push_back(T);
  const core::EnsembleSlaves a(s.sys, m, log, T, with), b(s.sys, m, empty, T, without);
  const Eigen::Index N = state.range(0);
  // Slaves moving into both stops (gamma < 0), so every impact has work to do.
  Eigen::MatrixXd X0 = s.X0.leftCols(N);
  X0.bottomRows(2).array() = -1.0 - X0.bottomRows(2).array().abs();
  const bool impacts = state.range(1) == 1;
  for (auto _ : state) {
    auto r = impacts ? a.run(X0) : b.run(X0);
    benchmark::DoNotOptimize(r.data());
  }
  state.counters["ns_per_slave_instant"] =
      benchmark::Counter(static_cast<double>(state.iterations() * N) * K,
                         benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}
BENCHMARK(BM_EnsembleImpact)
    ->ArgsProduct({{10000}, {0, 1}})
    ->ArgNames({"N", "impacts"})
    ->Unit(benchmark::kMillisecond);

// The batched m = 2 kernel alone (laws::BatchedImpact::column in the ensemble's loop shape):
// gamma_J gathered from a 4 x N velocity block, the two Poisson LCPs, the velocity update. The
// coupled Delassus block of the tutorial chain (G = [[1, -1], [-1, 2]]); pre-impact velocities
// spread over all four active sets.
void BM_BatchedImpactKernel(benchmark::State& state) {
  Eigen::Matrix2d G;
  G << 1.0, -1.0, -1.0, 2.0;
  const laws::ImpactLaw law{laws::ImpactLawKind::Poisson, Eigen::Vector2d(0.7, 0.7)};
  const laws::BatchedImpact kernel(law, G, laws::ContactSet({0, 1}));
  const Eigen::Index N = state.range(0);
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> U(-1.0, 0.5);
  Eigen::MatrixXd X(4, N);
  for (Eigen::Index j = 0; j < N; ++j) X.col(j) << U(rng), U(rng), U(rng), U(rng);
  Eigen::Matrix<double, 2, 2> Wt, MinvW;  // gamma = W^T u, u += M^-1 W Lambda (identity M)
  Wt << 0.0, 1.0, 1.0, -1.0;
  MinvW = Wt.transpose();
  const Eigen::MatrixXd X0 = X;
  for (auto _ : state) {
    for (Eigen::Index j = 0; j < N; ++j) {
      double* u = X.col(j).data() + 2;
      const double g[2] = {Wt(0, 0) * u[0] + Wt(0, 1) * u[1], Wt(1, 0) * u[0] + Wt(1, 1) * u[1]};
      double L[2] = {}, gp[2] = {};
      kernel.column(g, L, gp);
      u[0] += MinvW(0, 0) * L[0] + MinvW(0, 1) * L[1];
      u[1] += MinvW(1, 0) * L[0] + MinvW(1, 1) * L[1];
    }
    benchmark::DoNotOptimize(X.data());
    benchmark::ClobberMemory();
    state.PauseTiming();
    X = X0;  // the same pre-impact velocities every iteration
    state.ResumeTiming();
  }
  state.counters["s_per_slave"] =
      benchmark::Counter(static_cast<double>(state.iterations() * N),
                         benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}
BENCHMARK(BM_BatchedImpactKernel)->Arg(10000);

double threadCpuSeconds() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

// The study of issue 16 in one run: 10,000 double-mass trials x 200 s by the per-trial exact
// path (V at every grid sample, as the Monte-Carlo today) and by the ensemble (one thread, V at
// the checkpoints and envelope instants), thread CPU seconds of each and their ratio.
void BM_Study10k(benchmark::State& state) {
  Setup& s = setup();
  core::SimulationOptions opt;
  opt.integrator.kind = core::IntegratorKind::Exact;
  opt.dt_output = 0.01;
  core::EnsembleOptions eo;
  eo.requested_times = s.requested;
  eo.simulation.integrator.kind = core::IntegratorKind::Exact;
  Eigen::VectorXd dq(2), du(2);
  double per_trial = 0.0, ensemble = 0.0, sink = 0.0;
  for (auto _ : state) {
    const double t0 = threadCpuSeconds();
    for (Eigen::Index j = 0; j < s.X0.cols(); ++j) {
      core::RunHooks hooks;
      hooks.on_sample = [&](const core::Sample& smp) {
        if (smp.kind != core::SampleKind::Grid) return;
        const auto k = static_cast<std::size_t>(std::llround(smp.t / 0.01));
        if (k >= s.q.size()) return;
        dq.noalias() = s.q[k] - smp.q_s;
        du.noalias() = s.u[k] - smp.u_s;
        sink += s.sys.incrementalEnergy(dq, du);
      };
      const core::InitialState init{s.X0.col(j).head(2), s.X0.col(j).tail(2)};
      const auto r = core::simulateSlave(s.sys, s.master.log, init, kTEnd, opt, {}, hooks);
      benchmark::DoNotOptimize(r.final_state.q_s.data());
    }
    const double t1 = threadCpuSeconds();
    const core::EnsembleSlaves ens(s.sys, s.master, s.master.log, kTEnd, eo);
    auto r = ens.run(s.X0);
    benchmark::DoNotOptimize(r.data());
    const double t2 = threadCpuSeconds();
    per_trial += t1 - t0;
    ensemble += t2 - t1;
  }
  benchmark::DoNotOptimize(sink);
  const auto n = static_cast<double>(state.iterations());
  state.counters["per_trial_exact_cpu_s"] = per_trial / n;
  state.counters["ensemble_cpu_s"] = ensemble / n;
  state.counters["speedup"] = per_trial / ensemble;
}
BENCHMARK(BM_Study10k)->Iterations(1)->Unit(benchmark::kSecond);

}  // namespace

BENCHMARK_MAIN();
