// Speed of `impactkit certify` (issue 3): exact certification for m = 2..8 and both laws,
// sampled pairs per second, a Poisson m = 2 certification (exact + 1e5 samples), the 101 x 101
// restitution sweep. Targets: Poisson m = 2 certification < 0.2 s, sweep < 5 s, exact Newton
// m = 8 < 1 s. Run: build-*/benchmarks/bench_certify (docs/certification.md has the numbers).

#include <benchmark/benchmark.h>

#include <Eigen/Cholesky>
#include <random>

#include "impactkit/proofs_checks/certification.hpp"
#include "impactkit/proofs_checks/exact_certificate.hpp"
#include "impactkit/proofs_checks/restitution_sweep.hpp"
#include "impactkit/proofs_checks/sampled_monotonicity.hpp"

namespace pc = impactkit::proofs_checks;
namespace laws = impactkit::laws;

namespace {

// A fixed, fully coupled system with f = m + 1 and restitution eps_i in [0.4, 0.6].
pc::CertificationProblem benchProblem(int m, laws::ImpactLawKind kind) {
  std::mt19937_64 rng(2026);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const int f = m + 1;
  const Eigen::MatrixXd A = Eigen::MatrixXd::NullaryExpr(f, f, [&] { return u(rng); });
  const Eigen::MatrixXd M = A * A.transpose() + Eigen::MatrixXd::Identity(f, f);
  const Eigen::MatrixXd W = Eigen::MatrixXd::NullaryExpr(f, m, [&] { return u(rng); });
  const Eigen::VectorXd eps = Eigen::VectorXd::NullaryExpr(m, [&] { return 0.5 + 0.1 * u(rng); });
  return pc::CertificationProblem(M, W, laws::ImpactLaw{kind, eps},
                                  pc::CertificationDomain::Switched, {laws::ContactSet::all(m)});
}

void BM_ExactCertificate(benchmark::State& state, laws::ImpactLawKind kind) {
  const auto p = benchProblem(static_cast<int>(state.range(0)), kind);
  std::size_t pieces = 0;
  for (auto _ : state) {
    const auto cert = pc::certifyExactly(p);
    pieces = cert.pieces.size();
    benchmark::DoNotOptimize(cert.L_S);
  }
  state.counters["full_dim_pieces"] = static_cast<double>(pieces);
}
BENCHMARK_CAPTURE(BM_ExactCertificate, newton, laws::ImpactLawKind::Newton)
    ->DenseRange(2, 8)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_ExactCertificate, poisson, laws::ImpactLawKind::Poisson)
    ->DenseRange(2, 8)
    ->Unit(benchmark::kMillisecond);

void BM_SampledPairs(benchmark::State& state, laws::ImpactLawKind kind) {
  const auto p = benchProblem(static_cast<int>(state.range(0)), kind);
  pc::SampledOptions o;
  o.samples = 20000;
  for (auto _ : state) benchmark::DoNotOptimize(pc::sampleMonotonicity(p, o).max_ratio_S);
  state.SetItemsProcessed(state.iterations() * o.samples);  // pairs per second
}
BENCHMARK_CAPTURE(BM_SampledPairs, newton, laws::ImpactLawKind::Newton)
    ->Arg(2)
    ->Arg(8)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_SampledPairs, poisson, laws::ImpactLawKind::Poisson)
    ->Arg(2)
    ->Arg(8)
    ->Unit(benchmark::kMillisecond);

// The target: exact certificate + 1e5 sampled pairs + agreement, Poisson, m = 2.
void BM_PoissonCertificationM2(benchmark::State& state) {
  const auto p = benchProblem(2, laws::ImpactLawKind::Poisson);
  pc::CertificationOptions o;
  o.sampled.samples = 100000;
  for (auto _ : state) benchmark::DoNotOptimize(pc::certify(p, o).agree);
}
BENCHMARK(BM_PoissonCertificationM2)->Unit(benchmark::kMillisecond);

void BM_Sweep101(benchmark::State& state, laws::ImpactLawKind kind) {
  const auto p = benchProblem(2, kind);
  for (auto _ : state) benchmark::DoNotOptimize(pc::sweepRestitution(p).monotone_points);
}
BENCHMARK_CAPTURE(BM_Sweep101, newton, laws::ImpactLawKind::Newton)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Sweep101, poisson, laws::ImpactLawKind::Poisson)
    ->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
