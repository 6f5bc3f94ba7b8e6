// Benchmarks of the pipeline's stages (docs/performance.md): design synthesis, assembly of
// the closed loop, CVODE runs (with and without the optimised N_Vector kernels), scaling in N.

#include <benchmark/benchmark.h>

#include <map>

#include "formpursuit/closed_loop_system.hpp"
#include "formpursuit/design.hpp"
#include "formpursuit/generate.hpp"
#include "formpursuit/graph.hpp"
#include "formpursuit/integrate.hpp"

namespace formpursuit {
namespace {

/// Generated scenario with N drones and N / 100 (at least 1) seers, cached per N.
const Scenario& generated(int n) {
  static std::map<int, Scenario> cache;
  auto it = cache.find(n);
  if (it != cache.end()) return it->second;
  GenerateOptions g;
  g.drones = n;
  g.seers = std::max(1, n / 100);
  return cache.emplace(n, generate_scenario(g)).first->second;
}

const Scenario& scenario_for(int n) {
  static const Scenario paper = paper_scenario();
  return n == 0 ? paper : generated(n);
}

ClosedLoopSystem build(const Scenario& s) {
  return ClosedLoopSystem(s, analyze_graph(s), design_network(s), Coordinates::physical);
}

void BM_DesignNetwork(benchmark::State& state) {
  const Scenario& s = scenario_for(static_cast<int>(state.range(0)));
  for (auto _ : state) benchmark::DoNotOptimize(design_network(s));
}
BENCHMARK(BM_DesignNetwork)->Arg(0)->Arg(1000)->Unit(benchmark::kMillisecond);

void BM_Assemble(benchmark::State& state) {
  const Scenario& s = scenario_for(static_cast<int>(state.range(0)));
  const GraphAnalysis graph = analyze_graph(s);
  const NetworkDesign design = design_network(s);
  for (auto _ : state) {
    ClosedLoopSystem system(s, graph, design, Coordinates::physical);
    benchmark::DoNotOptimize(system.A().nonZeros());
  }
}
BENCHMARK(BM_Assemble)->Arg(0)->Arg(100)->Arg(1000)->Arg(10000)->Unit(benchmark::kMillisecond);

/// One CVODE BDF run over [0, t_end] with 0.05 s outputs. Args: N (0 = paper), fast ops
/// (0/1), -log10 rtol.
void BM_Cvode(benchmark::State& state) {
  const Scenario& s = scenario_for(static_cast<int>(state.range(0)));
  const ClosedLoopSystem system = build(s);
  const Eigen::VectorXd x0 = system.initial_state();
  CvodeOptions o;
  o.fast_vector_ops = state.range(1) != 0;
  o.rtol = o.atol = std::pow(10.0, -static_cast<double>(state.range(2)));
  const std::vector<double> times = output_times(state.range(0) == 0 ? 60.0 : 10.0, 0.05);
  long steps = 0;
  for (auto _ : state) {
    auto integrator = make_cvode_integrator(system.A(), o);
    const IntegrationResult r = integrator->integrate(x0, times, [](std::size_t, double, const auto&) { return true; });
    steps = r.stats.steps;
  }
  state.counters["states"] = static_cast<double>(system.dim());
  state.counters["nnz"] = static_cast<double>(system.A().nonZeros());
  state.counters["steps"] = static_cast<double>(steps);
}
BENCHMARK(BM_Cvode)
    ->Args({0, 0, 10})->Args({0, 1, 10})      // paper, 60 s, rtol 1e-10: stock vs fast ops
    ->Args({100, 0, 8})->Args({100, 1, 8})    // generated, 10 s, rtol 1e-8
    ->Args({1000, 0, 8})->Args({1000, 1, 8})
    ->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace formpursuit

BENCHMARK_MAIN();
