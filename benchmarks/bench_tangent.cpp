// Tangent propagation cost (docs/tangent.md): the double-mass master over T simulated seconds,
// plain (simulateMaster, exact integrator, output grid T) against the same run with its full
// 2f x 2f tangent (core::fundamentalMatrix) and with the propagator stepped every 1 s carrying
// k = 2 tangent columns (what a Lyapunov run does), in one process; wall time per event
// (docs/benchmarks.md, "Tangent dynamics").

#include <benchmark/benchmark.h>

#include <Eigen/QR>

#include "impactkit/core/engine/master_simulation.hpp"
#include "impactkit/core/examples/examples.hpp"
#include "impactkit/core/tangent/tangent_propagator.hpp"

namespace {

using namespace impactkit;

Eigen::VectorXd initialState(const core::SystemDescription& d) {
  Eigen::VectorXd x(2 * d.dofs());
  x << d.master->q0, d.master->u0;
  return x;
}

void setEventCounters(benchmark::State& state, std::size_t events) {
  state.counters["events"] = static_cast<double>(events);
  state.counters["per_event"] =
      benchmark::Counter(static_cast<double>(events) * static_cast<double>(state.iterations()),
                         benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}

void BM_PlainMaster(benchmark::State& state) {
  const core::LinearLagrangianSystem sys(core::doubleMassExample());
  const double T = static_cast<double>(state.range(0));
  core::SimulationOptions opt;
  opt.integrator.kind = core::IntegratorKind::Exact;
  opt.dt_output = T;
  std::size_t events = 0;
  for (auto _ : state) {
    const auto r = core::simulateMaster(sys, *sys.description().master, T, opt);
    events = r.log.size();
    benchmark::DoNotOptimize(r.final_state.q_m.data());
  }
  setEventCounters(state, events);
}
BENCHMARK(BM_PlainMaster)->Arg(100)->Arg(1000)->ArgName("T")->Unit(benchmark::kMillisecond);

// The tangent benchmarks' one fixture: the double mass over T = range(0) simulated seconds,
// the tangent without kept saltation matrices; `run(sys, T, options)` does one run and returns
// its event instants.
template <class Run>
void tangentBenchmark(benchmark::State& state, Run run) {
  const core::LinearLagrangianSystem sys(core::doubleMassExample());
  const double T = static_cast<double>(state.range(0));
  core::TangentOptions opt;
  opt.keep_saltation_matrices = false;
  std::size_t events = 0;
  for (auto _ : state) events = run(sys, T, opt);
  setEventCounters(state, events);
}

void BM_FundamentalMatrix(benchmark::State& state) {
  tangentBenchmark(state, [](const core::LinearLagrangianSystem& sys, double T,
                             const core::TangentOptions& opt) {
    const auto r = core::fundamentalMatrix(sys, initialState(sys.description()), 0.0, T, opt);
    benchmark::DoNotOptimize(r.Phi.data());
    return r.events.size();
  });
}
BENCHMARK(BM_FundamentalMatrix)->Arg(100)->Arg(1000)->ArgName("T")->Unit(benchmark::kMillisecond);

void BM_PropagatorStepped(benchmark::State& state) {
  tangentBenchmark(state, [](const core::LinearLagrangianSystem& sys, double T,
                             const core::TangentOptions& opt) {
    core::TangentPropagator p(sys, initialState(sys.description()), 0.0, opt);
    Eigen::MatrixXd Q = Eigen::MatrixXd::Identity(4, 2);
    std::size_t events = 0;
    for (double t = 1.0; t <= T; t += 1.0) {
      p.advanceTo(t, Q);
      events += p.lastStep().events.size();
      Q = Q.householderQr().householderQ() * Eigen::MatrixXd::Identity(4, 2);  // renormalise
    }
    benchmark::DoNotOptimize(Q.data());
    return events;
  });
}
BENCHMARK(BM_PropagatorStepped)->Arg(100)->Arg(1000)->ArgName("T")->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
