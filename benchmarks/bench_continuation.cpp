// One continuation step (docs/periodic.md, "Continuation"): the impact oscillator's period-1
// branch in omega from 2.5 with a fixed arclength step 0.005 (no special point in the range),
// 20 steps after the first orbit's shooting (22 rows: start, 20 steps, the end row repeating
// the last point); the counter `per_step` is the time of one
// predictor-corrector step with its test functions (docs/benchmarks.md, "Periodic orbits").

#include <benchmark/benchmark.h>

#include <chrono>

#include "impactkit/analysis/continuation.hpp"
#include "impactkit/core/examples/examples.hpp"

namespace {

using namespace impactkit;

void BM_ContinuationSteps(benchmark::State& state) {
  const core::SystemDescription d = core::impactOscillatorExample();
  const core::LinearLagrangianSystem sys(d);
  const analysis::StroboscopicMap map(sys, {});
  const Eigen::VectorXd x = analysis::findPeriodicOrbit(map, analysis::stroboscopicTransient(
                                                                 map, Eigen::Vector2d(0, 0), 30))
                                .x0;
  analysis::ContinuationOptions o;
  o.parameter = analysis::parseSystemParameter("omega");
  o.from = 2.5;
  o.to = 2.55;
  o.initial_step = o.max_step = 0.002;
  o.max_points = 21;
  o.orbit.samples_per_period = static_cast<int>(state.range(0));
  std::size_t points = 0;
  for (auto _ : state) {
    const auto r = analysis::continuePeriodicOrbit(d, x, o);
    points = r.branches[0].points.size();
    benchmark::DoNotOptimize(r.branches[0].points.back().x.data());
  }
  state.counters["points"] = static_cast<double>(points);
  state.counters["per_step"] = benchmark::Counter(
      static_cast<double>(points - 2),
      benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
}
BENCHMARK(BM_ContinuationSteps)
    ->Arg(100)
    ->Arg(1000)
    ->ArgName("samples")
    ->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
