// Event-driven simulation speed: simulated seconds per wall second for the double-mass master
// alone and master + slave, at the default tolerances (docs/simulation.md), with CVODE
// (second argument 0) and with the exact flow (1), in the same process so that the two can be
// compared side by side (docs/benchmarks.md). The output grid is 1 s: the samples cost nothing
// here, as nothing is written.

#include <benchmark/benchmark.h>

#include "impactkit/core/engine/master_simulation.hpp"
#include "impactkit/core/engine/slave_simulation.hpp"
#include "impactkit/core/examples/examples.hpp"

namespace {

using namespace impactkit;

core::SimulationOptions benchmarkOptions(const benchmark::State& state) {
  core::SimulationOptions opt;
  opt.dt_output = 1.0;
  opt.integrator.kind =
      state.range(1) == 0 ? core::IntegratorKind::Cvode : core::IntegratorKind::Exact;
  return opt;
}

void BM_DoubleMassMaster(benchmark::State& state) {
  const core::LinearLagrangianSystem sys(core::doubleMassExample());
  const double T = static_cast<double>(state.range(0));
  const core::SimulationOptions opt = benchmarkOptions(state);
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
BENCHMARK(BM_DoubleMassMaster)
    ->ArgsProduct({{100, 1000}, {0, 1}})
    ->ArgNames({"T", "exact"})
    ->Unit(benchmark::kMillisecond);

// Master + slave (observer) over T = state.range(0) simulated seconds of `description`.
void runObserverBenchmark(benchmark::State& state, const core::SystemDescription& description) {
  const core::LinearLagrangianSystem sys(description);
  const auto& d = sys.description();
  const double T = static_cast<double>(state.range(0));
  const core::SimulationOptions opt = benchmarkOptions(state);
  std::size_t events = 0;
  for (auto _ : state) {
    const auto r = core::simulateObserver(sys, *d.master, *d.slave, T, opt);
    events = r.log.size();
    benchmark::DoNotOptimize(r.final_state.e.data());
  }
  state.counters["events"] = static_cast<double>(events);
  state.counters["simulated_s_per_wall_s"] =
      benchmark::Counter(T * static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}

void BM_DoubleMassObserver(benchmark::State& state) {
  runObserverBenchmark(state, core::doubleMassExample());
}
BENCHMARK(BM_DoubleMassObserver)
    ->ArgsProduct({{100, 1000}, {0, 1}})
    ->ArgNames({"T", "exact"})
    ->Unit(benchmark::kMillisecond);

void BM_BeamObserver(benchmark::State& state) {
  runObserverBenchmark(state, core::beamExample());
}
BENCHMARK(BM_BeamObserver)
    ->ArgsProduct({{100}, {0, 1}})
    ->ArgNames({"T", "exact"})
    ->Unit(benchmark::kMillisecond);

// Large systems (issue 16): the beam with N = range(0) Galerkin modes and m = range(1) supports,
// observer over T = range(3) s, CVODE (range(2) = 0) or exact (1). docs/benchmarks.md, "Large
// systems", has the before/after table (scripts/bench-large-systems runs both trees' CLIs).
void BM_LargeBeamObserver(benchmark::State& state) {
  core::BeamParameters p;
  p.modes = static_cast<int>(state.range(0));
  p.contacts = static_cast<int>(state.range(1));
  const core::LinearLagrangianSystem sys(core::beamExample(p));
  const auto& d = sys.description();
  const double T = static_cast<double>(state.range(3));
  core::SimulationOptions opt;
  opt.dt_output = 1.0;
  opt.integrator.kind =
      state.range(2) == 0 ? core::IntegratorKind::Cvode : core::IntegratorKind::Exact;
  std::size_t events = 0;
  for (auto _ : state) {
    const auto r = core::simulateObserver(sys, *d.master, *d.slave, T, opt);
    events = r.log.size();
    benchmark::DoNotOptimize(r.final_state.e.data());
  }
  state.counters["events"] = static_cast<double>(events);
}
BENCHMARK(BM_LargeBeamObserver)
    ->ArgsProduct({{10, 30, 100}, {4}, {1}, {1}})  // m <= f: W of full column rank
    ->ArgsProduct({{30}, {1, 2, 4, 8}, {1}, {1}})
    ->ArgNames({"modes", "contacts", "exact", "T"})
    ->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
