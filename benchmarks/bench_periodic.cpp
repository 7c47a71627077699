// One shooting solve (docs/periodic.md): Newton on P_1(x) = x for the impact oscillator's
// period-1 orbit from a guess 0.01/0.02 off (five evaluations of P_1 with its tangent, one per
// iteration, plus the orbit's description), and one evaluation of P_1 with DP_1 alone
// (docs/benchmarks.md, "Periodic orbits").

#include <benchmark/benchmark.h>

#include "impactkit/analysis/periodic_orbit.hpp"
#include "impactkit/core/examples/examples.hpp"

namespace {

using namespace impactkit;

void BM_ShootingSolve(benchmark::State& state) {
  const core::LinearLagrangianSystem sys(core::impactOscillatorExample());
  const analysis::StroboscopicMap map(sys, {});
  const Eigen::VectorXd x = analysis::findPeriodicOrbit(map, analysis::stroboscopicTransient(
                                                                 map, Eigen::Vector2d(0, 0), 30))
                                .x0;
  const Eigen::VectorXd guess = x + Eigen::Vector2d(0.01, -0.02);
  analysis::PeriodicOrbitOptions opt;
  opt.samples_per_period = static_cast<int>(state.range(0));
  std::size_t iterations = 0;
  for (auto _ : state) {
    const auto orbit = analysis::findPeriodicOrbit(map, guess, opt);
    iterations = orbit.history.size();
    benchmark::DoNotOptimize(orbit.x0.data());
  }
  state.counters["evaluations"] = static_cast<double>(iterations);
}
BENCHMARK(BM_ShootingSolve)->Arg(100)->Arg(1000)->ArgName("samples")->Unit(benchmark::kMicrosecond);

void BM_MapWithJacobian(benchmark::State& state) {
  const core::LinearLagrangianSystem sys(core::impactOscillatorExample());
  const analysis::StroboscopicMap map(sys, {});
  const Eigen::VectorXd x = analysis::stroboscopicTransient(map, Eigen::Vector2d(0, 0), 30);
  for (auto _ : state) {
    const auto r = map.evaluate(x);
    benchmark::DoNotOptimize(r.Phi.data());
  }
}
BENCHMARK(BM_MapWithJacobian)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
