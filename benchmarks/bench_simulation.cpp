// Event-driven simulation speed: simulated seconds per wall second (the "items" counter) for the
// double-mass master alone and master + slave, at the default tolerances (docs/simulation.md).

#include <benchmark/benchmark.h>

#include "impactkit/core/examples.hpp"
#include "impactkit/core/master_simulation.hpp"
#include "impactkit/core/slave_simulation.hpp"

namespace {

using namespace impactkit;

void BM_DoubleMassMaster(benchmark::State& state) {
  const core::LinearLagrangianSystem sys(core::doubleMassExample());
  const double T = static_cast<double>(state.range(0));
  core::SimulationOptions opt;
  opt.dt_output = 1.0;
  std::size_t events = 0;
  for (auto _ : state) {
    const auto r = core::simulateMaster(sys, *sys.description().master, T, opt);
    events = r.log.size();
    benchmark::DoNotOptimize(r.final_state.q_m.data());
  }
  state.counters["simulated_s_per_wall_s"] =
      benchmark::Counter(T * static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["events"] = static_cast<double>(events);
}
BENCHMARK(BM_DoubleMassMaster)->Arg(100)->Arg(1000)->Unit(benchmark::kMillisecond);

// Master + slave (observer) over T = state.range(0) simulated seconds of `description`.
void runObserverBenchmark(benchmark::State& state, const core::SystemDescription& description) {
  const core::LinearLagrangianSystem sys(description);
  const auto& d = sys.description();
  const double T = static_cast<double>(state.range(0));
  core::SimulationOptions opt;
  opt.dt_output = 1.0;
  for (auto _ : state) {
    const auto r = core::simulateObserver(sys, *d.master, *d.slave, T, opt);
    benchmark::DoNotOptimize(r.final_state.e.data());
  }
  state.counters["simulated_s_per_wall_s"] =
      benchmark::Counter(T * static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}

void BM_DoubleMassObserver(benchmark::State& state) {
  runObserverBenchmark(state, core::doubleMassExample());
}
BENCHMARK(BM_DoubleMassObserver)->Arg(100)->Arg(1000)->Unit(benchmark::kMillisecond);

void BM_BeamObserver(benchmark::State& state) {
  runObserverBenchmark(state, core::beamExample());
}
BENCHMARK(BM_BeamObserver)->Arg(100)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
