// Time-stepper speed (issue 5 target: < 1 us a step for the double-mass master + slave at
// h = 1e-4): nanoseconds per step (the "ns_per_step" counter, CPU time) of the V-preserving and
// the Moreau-Jean schemes, and of the master alone. dt_output = 1 s and no sample hook, so the
// timed loop is the step loop itself (docs/benchmarks.md).

#include <benchmark/benchmark.h>

#include "impactkit/core/engine/master_simulation.hpp"
#include "impactkit/core/engine/slave_simulation.hpp"
#include "impactkit/core/examples/examples.hpp"

namespace {

using namespace impactkit;

constexpr double kStep = 1e-4;
constexpr double kHorizon = 100.0;  // 1e6 steps per run

core::SimulationOptions options(core::TimeSteppingScheme scheme) {
  core::SimulationOptions opt;
  opt.integrator.kind = core::IntegratorKind::TimeStep;
  opt.integrator.time_stepping.scheme = scheme;
  opt.integrator.time_stepping.step = kStep;
  opt.dt_output = 1.0;
  return opt;
}

void perStep(benchmark::State& state, long steps) {
  state.counters["ns_per_step"] = benchmark::Counter(
      1e-9 * static_cast<double>(steps) * static_cast<double>(state.iterations()),
      benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  state.counters["steps"] = static_cast<double>(steps);
}

void observer(benchmark::State& state, core::TimeSteppingScheme scheme) {
  const core::LinearLagrangianSystem sys(core::doubleMassExample());
  const auto& d = sys.description();
  const auto opt = options(scheme);
  long steps = 0;
  for (auto _ : state) {
    const auto r = core::simulateObserver(sys, *d.master, *d.slave, kHorizon, opt);
    steps = r.cvode.steps;
    benchmark::DoNotOptimize(r.final_state.e.data());
  }
  perStep(state, steps);
}

void BM_ObserverVPreserving(benchmark::State& state) {
  observer(state, core::TimeSteppingScheme::VPreserving);
}
BENCHMARK(BM_ObserverVPreserving)->Unit(benchmark::kMillisecond);

void BM_ObserverMoreauJean(benchmark::State& state) {
  observer(state, core::TimeSteppingScheme::MoreauJean);
}
BENCHMARK(BM_ObserverMoreauJean)->Unit(benchmark::kMillisecond);

void BM_MasterVPreserving(benchmark::State& state) {
  const core::LinearLagrangianSystem sys(core::doubleMassExample());
  const auto opt = options(core::TimeSteppingScheme::VPreserving);
  long steps = 0;
  for (auto _ : state) {
    const auto r = core::simulateMaster(sys, *sys.description().master, kHorizon, opt);
    steps = r.cvode.steps;
    benchmark::DoNotOptimize(r.final_state.q_m.data());
  }
  perStep(state, steps);
}
BENCHMARK(BM_MasterVPreserving)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
