/// \file
/// \brief Benchmarks of the impact laws (eqs. 12-14) and the exact LCP solvers: Newton and
/// Poisson impacts for m = 1, 2, 3, 8 on random SPD Delassus matrices, with enumeration and with
/// principal pivoting forced (the general kernel of lcp.cpp) and with LcpMethod::Automatic (what
/// the library uses by default: the fixed-size LCP kernel, laws/src/lcp_small_fixed.hpp, for |J| <=
/// 3). Results and the command are recorded in docs/benchmarks.md.
///
/// Each benchmark cycles through a fixed bank of pre-impact velocities (fixed seed) so branch
/// prediction does not see one input forever; ImpactOutcome and ImpactWorkspace are reused, so
/// the loop allocates nothing.

#include <benchmark/benchmark.h>

#include <Eigen/Core>
#include <random>
#include <vector>

#include "impactkit/laws/impact_law.hpp"
#include "impactkit/laws/lcp.hpp"

namespace laws = impactkit::laws;

namespace {

constexpr int kBankSize = 64;

struct Problem {
  Eigen::MatrixXd G;
  Eigen::VectorXd restitution;
  std::vector<Eigen::VectorXd> gamma_minus;  // kBankSize pre-impact velocities
  laws::ContactSet closed;
};

// G = B B^T + 0.5 I (B uniform in [-1, 1]); restitution in [0, 1]; gamma- uniform in
// [-1.5, 0.5), so 3 of 4 entries approach on average; all contacts closed.
Problem makeProblem(int m) {
  std::mt19937 rng(12345U + static_cast<unsigned>(m));
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Problem p;
  Eigen::MatrixXd B(m, m);
  for (int i = 0; i < m; ++i) {
    for (int j = 0; j < m; ++j) B(i, j) = u(rng);
  }
  p.G = B * B.transpose() + 0.5 * Eigen::MatrixXd::Identity(m, m);
  p.restitution.resize(m);
  for (int i = 0; i < m; ++i) p.restitution(i) = 0.5 * (u(rng) + 1.0);
  for (int k = 0; k < kBankSize; ++k) {
    Eigen::VectorXd g(m);
    for (int i = 0; i < m; ++i) g(i) = u(rng) - 0.5;
    p.gamma_minus.push_back(g);
  }
  p.closed = laws::ContactSet::all(m);
  return p;
}

// The benchmark argument "method": 0 enumeration, 1 pivoting, 2 automatic.
laws::LcpMethod method(int index) {
  switch (index) {
    case 0:
      return laws::LcpMethod::Enumeration;
    case 1:
      return laws::LcpMethod::PrincipalPivoting;
    default:
      return laws::LcpMethod::Automatic;
  }
}

laws::LcpOptions options(int index) {
  laws::LcpOptions o;
  o.method = method(index);
  return o;
}

template <laws::ImpactLawKind Kind>
void BM_Impact(benchmark::State& state) {
  const int m = static_cast<int>(state.range(0));
  const Problem p = makeProblem(m);
  const laws::LcpOptions lcp = options(static_cast<int>(state.range(1)));
  laws::ImpactOutcome out;
  laws::ImpactWorkspace ws;
  std::size_t k = 0;
  for (auto _ : state) {
    const Eigen::VectorXd& gm = p.gamma_minus[k];
    k = (k + 1) % kBankSize;
    if constexpr (Kind == laws::ImpactLawKind::Newton) {
      laws::newtonImpact(p.G, p.restitution, gm, p.closed, out, ws, lcp);
    } else {
      laws::poissonImpact(p.G, p.restitution, gm, p.closed, out, ws, lcp);
    }
    benchmark::DoNotOptimize(out.gamma_plus.data());
    benchmark::ClobberMemory();
  }
  state.SetLabel(laws::toString(method(static_cast<int>(state.range(1)))));
}

// One LCP (the unit Siconos' Lemke is compared with): 0 <= z ⊥ G z + q >= 0.
void BM_Lcp(benchmark::State& state) {
  const int m = static_cast<int>(state.range(0));
  const Problem p = makeProblem(m);
  const laws::LcpOptions lcp = options(static_cast<int>(state.range(1)));
  laws::LcpSolution s;
  std::size_t k = 0;
  for (auto _ : state) {
    laws::solveLcp(p.G, p.gamma_minus[k], s, lcp);
    k = (k + 1) % kBankSize;
    benchmark::DoNotOptimize(s.z.data());
    benchmark::ClobberMemory();
  }
  state.SetLabel(laws::toString(method(static_cast<int>(state.range(1)))));
}

void sizes(benchmark::internal::Benchmark* b) {
  b->ArgNames({"m", "method"});
  for (int index : {0, 1, 2}) {
    for (int m : {1, 2, 3, 8}) b->Args({m, index});
  }
}

}  // namespace

BENCHMARK_TEMPLATE(BM_Impact, laws::ImpactLawKind::Newton)->Apply(sizes);
BENCHMARK_TEMPLATE(BM_Impact, laws::ImpactLawKind::Poisson)->Apply(sizes);
BENCHMARK(BM_Lcp)->Apply(sizes);

BENCHMARK_MAIN();
