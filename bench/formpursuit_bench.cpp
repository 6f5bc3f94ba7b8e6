// Benchmarks of the pipeline's stages (docs/performance.md): design synthesis, assembly of
// the closed loop, CVODE runs (with and without the optimised N_Vector kernels), scaling in N.

#include <benchmark/benchmark.h>

#include <cmath>
#include <map>
#include <set>
#include <utility>
#include <vector>

#include <klu.h>

#include <unsupported/Eigen/MatrixFunctions>

#include "formpursuit/certify/certification.hpp"
#include "formpursuit/loop/closed_loop_system.hpp"
#include "formpursuit/design/design.hpp"
#include "formpursuit/model/generate.hpp"
#include "formpursuit/network/graph.hpp"
#include "formpursuit/batch/montecarlo.hpp"
#include "formpursuit/ode/integrate.hpp"
#include "formpursuit/ode/structured_propagator.hpp"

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
BENCHMARK(BM_DesignNetwork)->Arg(0)->Arg(1000)->Arg(10000)->Unit(benchmark::kMillisecond);

/// certify_network (graph, design, per-drone certification on K threads, network checks).
/// Args: N (0 = paper), K.
void BM_CertifyNetwork(benchmark::State& state) {
  const Scenario& s = scenario_for(static_cast<int>(state.range(0)));
  for (auto _ : state) benchmark::DoNotOptimize(certify_network(s, static_cast<unsigned>(state.range(1))));
}
BENCHMARK(BM_CertifyNetwork)->Args({1000, 1})->Args({1000, 2})->Unit(benchmark::kMillisecond)->UseRealTime();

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

/// Dense exact propagator vs CVODE for the same run: 60 s with dt = 0.05 s (1201 outputs),
/// physical coordinates, on the paper scenario (N = 4) or a generated one (N drones, one seer
/// for N < 200; N = 1, 2, 3 locate the crossover). Args:
///   N (4 = the paper scenario);
///   method: 0 = expm (expm(A dt) once, then a dense mat-vec per output), 1 = CVODE BDF + KLU
///           (the other CvodeOptions default), 2 = expm(A dt) alone (the setup part of 0),
///           3 = the structured exact propagator (make_structured_exact_integrator, what
///           --method expm runs), 4 = its blocks alone (structure and small exponentials);
///   -log10 of rtol = atol (CVODE only).
/// The timed region is the integrator's construction plus integrate() (the exact integrator
/// recomputes expm in every integrate() call); the assembly of A is not timed.
/// docs/performance.md section 5 has the figures and the crossover.
void BM_Crossover(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const Scenario& s = n == 4 ? scenario_for(0) : scenario_for(n);
  const ClosedLoopSystem system = build(s);
  const Eigen::VectorXd x0 = system.initial_state();
  const bool exact = state.range(1) == 0;
  const bool structured = state.range(1) == 3;
  if (state.range(1) == 4) {  // the structured propagator's setup: structure and blocks of dt
    for (auto _ : state) {
      StructuredPropagator p(system.A());
      p.select(0.05);
      benchmark::DoNotOptimize(&p);
    }
    state.SetLabel("structured blocks only");
    state.counters["states"] = static_cast<double>(system.dim());
    state.counters["largest_block"] = static_cast<double>(PropagatorStructure::of(system.A()).largest_block());
    return;
  }
  if (state.range(1) == 2) {  // the expm alone (setup of method 0), no propagation
    const Eigen::MatrixXd Ah = Eigen::MatrixXd(system.A()) * 0.05;
    for (auto _ : state) benchmark::DoNotOptimize(Eigen::MatrixXd(Ah.exp()).data());
    state.SetLabel("expm(A dt) only");
    state.counters["states"] = static_cast<double>(system.dim());
    return;
  }
  CvodeOptions o;
  o.rtol = o.atol = std::pow(10.0, -static_cast<double>(state.range(2)));
  const std::vector<double> times = output_times(60.0, 0.05);
  IntegrationResult r;
  double checksum = 0.0;
  for (auto _ : state) {
    auto integrator = exact        ? make_exact_integrator(system.A())
                      : structured ? make_structured_exact_integrator(system.A())
                                   : make_cvode_integrator(system.A(), o);
    r = integrator->integrate(x0, times, [&](std::size_t k, double, const auto& x) {
      if (k + 1 == times.size()) checksum = x.norm();
      return true;
    });
    benchmark::DoNotOptimize(checksum);
  }
  state.SetLabel(exact ? "expm" : structured ? "structured expm" : "cvode-bdf-klu");
  state.counters["states"] = static_cast<double>(system.dim());
  state.counters["nnz"] = static_cast<double>(system.A().nonZeros());
  state.counters["steps"] = static_cast<double>(r.stats.steps);
  state.counters["outputs"] = static_cast<double>(r.outputs);
  state.counters["final_norm"] = checksum;
}
BENCHMARK(BM_Crossover)
    ->ArgsProduct({{1, 2, 3, 4, 10, 20, 40, 80, 160}, {0, 1, 2}, {8}})
    ->ArgsProduct({{1, 2, 3, 4, 10}, {1}, {10}})  // CVODE at simulate's default rtol = atol = 1e-10
    ->ArgsProduct({{4, 10, 20, 40, 80}, {3, 4}, {10}})  // the structured propagator
    ->ArgsProduct({{20, 40, 80}, {1}, {10}})
    ->Unit(benchmark::kMillisecond);

/// `montecarlo --simulate` on the paper scenario (w_i ~ uniform:0.3:0.7, the scenario's own
/// simulation block: 60 s, dt 0.05, rtol 1e-10): one sample per iteration, serial, CPU time;
/// items/s is samples per CPU-second. Arg: the sample index range start (fresh samples).
void BM_MonteCarloSimulate(benchmark::State& state) {
  MonteCarloSpec spec;
  spec.seed = 7;
  spec.w = Distribution::parse("uniform:0.3:0.7", "--w");
  spec.simulate = true;
  const MonteCarloEvaluator ev(paper_scenario(), spec);
  std::uint64_t k = 0;
  double checksum = 0.0;
  for (auto _ : state) {
    const SampleResult r = ev.evaluate(k++);
    checksum += r.simulation->final_error;
  }
  benchmark::DoNotOptimize(checksum);
  state.SetItemsProcessed(static_cast<std::int64_t>(k));
}
BENCHMARK(BM_MonteCarloSimulate)->Unit(benchmark::kMillisecond);

/// The graph variants of BM_KluFill, all on a generated scenario with N drones, N / 100 seers:
/// 0 the generator's local acyclic graph (window 5); 1 acyclic with in-neighbours drawn from
/// all earlier drones (window N); 2 variant 1 plus one in-neighbour per drone drawn uniformly
/// from the whole swarm (cycles: one giant strongly connected component); 3 variant 0 plus
/// the edge i + 1 -> i (cycles, but local); 4 the generator's lattice graph (acyclic, local);
/// 5 the lattice with two-way links (`generate --graph lattice --undirected`: a 3-D mesh).
Scenario fill_scenario(int n, int variant) {
  GenerateOptions g;
  g.drones = n;
  g.seers = std::max(1, n / 100);
  g.window = variant == 1 || variant == 2 ? n : 5;
  if (variant == 4 || variant == 5) g.graph = GeneratedGraph::lattice;
  g.undirected = variant == 5;
  Scenario s = generate_scenario(g);
  if (variant == 2 || variant == 3) {
    std::set<std::pair<int, int>> edges;
    for (const Edge& e : s.edges) edges.emplace(e.from, e.to);
    SplitMix64 rng(12345);
    for (int to = 2; to <= n; ++to) {  // never into drone 1: it stays the only source component
      const int from = variant == 2 ? 1 + static_cast<int>(rng.below(static_cast<std::uint64_t>(n))) : to + 1;
      if (from == to || from > n || !edges.emplace(from, to).second) continue;
      s.edges.push_back(Edge{from, to, 1.0});
    }
  }
  return s;
}

/// KLU's fill on M = I - gamma A (gamma = 0.01, a typical BDF gamma here) as CVODE's KLU
/// linear solver factors it: the CSR arrays passed as CSC (so M^T is factored, as
/// SUNLinSol_KLU does for CSR matrices), default klu_common (BTF on, AMD ordering). Timed:
/// klu_analyze + klu_factor. Counters: nnz(M), lnz + unz (diagonal blocks, the diagonal counted
/// in both), nzoff (entries of the off-diagonal BTF blocks, not factored) and
/// fill = (lnz + unz - n + nzoff) / nnz(M). Args: N, graph variant (fill_scenario).
void BM_KluFill(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const Scenario s = fill_scenario(n, static_cast<int>(state.range(1)));
  const ClosedLoopSystem system = build(s);
  SparseMatrixCSR M = -0.01 * system.A();
  for (Eigen::Index i = 0; i < M.rows(); ++i) M.coeffRef(i, i) += 1.0;
  M.makeCompressed();
  const int dim = static_cast<int>(M.rows());
  klu_common common;
  klu_defaults(&common);
  double lnz = 0, unz = 0, nzoff = 0, blocks = 0;
  for (auto _ : state) {
    klu_symbolic* symbolic = klu_analyze(dim, M.outerIndexPtr(), M.innerIndexPtr(), &common);
    klu_numeric* numeric = symbolic ? klu_factor(M.outerIndexPtr(), M.innerIndexPtr(), M.valuePtr(), symbolic, &common) : nullptr;
    if (!numeric) {
      state.SkipWithError("KLU failed");
      klu_free_symbolic(&symbolic, &common);
      return;
    }
    lnz = numeric->lnz, unz = numeric->unz, nzoff = numeric->nzoff, blocks = symbolic->nblocks;
    klu_free_numeric(&numeric, &common);
    klu_free_symbolic(&symbolic, &common);
  }
  const double nnz = static_cast<double>(M.nonZeros());
  state.counters["states"] = dim;
  state.counters["nnzM"] = nnz;
  state.counters["LU"] = lnz + unz;
  state.counters["nzoff"] = nzoff;
  state.counters["blocks"] = blocks;
  state.counters["fill"] = (lnz + unz - dim + nzoff) / nnz;
}
BENCHMARK(BM_KluFill)->ArgsProduct({{500, 1000, 4000}, {0, 1, 2, 3, 4, 5}})->Unit(benchmark::kMillisecond);

/// CVODE BDF with KLU or GMRES on a graph of fill_scenario: 10 s with 0.05 s outputs at
/// rtol = atol = 1e-8 (docs/simulation.md, "GMRES for graphs with cycles", has 60 s runs).
/// Args: N, graph variant (fill_scenario; 5 = undirected lattice), solver (0 = klu, 1 = gmres).
void BM_LinearSolver(benchmark::State& state) {
  const Scenario s = fill_scenario(static_cast<int>(state.range(0)), static_cast<int>(state.range(1)));
  const GraphAnalysis graph = analyze_graph(s);
  const ClosedLoopSystem system(s, graph, design_network(s), Coordinates::physical);
  CvodeOptions o;
  o.rtol = o.atol = 1e-8;
  if (state.range(2) == 1) {
    o.linear_solver = LinearSolverKind::gmres;
    o.groups = state_groups(system.layout(), graph);
  }
  const std::vector<double> times = output_times(10.0, 0.05);
  IntegratorStatistics stats;
  for (auto _ : state) {
    auto integrator = make_cvode_integrator(system.A(), o);
    stats = integrator->integrate(system.initial_state(), times, [](std::size_t, double, const auto&) { return true; }).stats;
  }
  state.counters["states"] = static_cast<double>(system.dim());
  state.counters["steps"] = static_cast<double>(stats.steps);
  state.counters["setups"] = static_cast<double>(stats.linear_setups);
  state.counters["krylov"] = static_cast<double>(stats.linear_iterations);
}
BENCHMARK(BM_LinearSolver)
    ->ArgsProduct({{1000}, {4, 5}, {0, 1}})  // directed and undirected lattice, klu and gmres
    ->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace formpursuit

// ---------------------------------------------------------------------------------------
// The machine's memory-streaming bound (docs/performance.md section 15): STREAM's triad
// a_i = b_i + s c_i and a read-only sum over arrays far larger than the caches (each of
// state.range(0) doubles; 2^24 doubles = 128 MiB). bytes_per_second counts the bytes the
// kernel names (24 per element for the triad, 8 for the sum), as STREAM does; a triad's
// write-allocate adds 8 more per element of real traffic.
void BM_StreamTriad(benchmark::State& state) {
  const std::size_t n = static_cast<std::size_t>(state.range(0));
  std::vector<double> a(n, 0.0), b(n, 1.0), c(n, 2.0);
  const double s = 3.0;
  for (auto _ : state) {
    double* __restrict pa = a.data();
    const double* __restrict pb = b.data();
    const double* __restrict pc = c.data();
    for (std::size_t i = 0; i < n; ++i) pa[i] = pb[i] + s * pc[i];
    benchmark::ClobberMemory();
  }
  state.SetBytesProcessed(static_cast<int64_t>(state.iterations()) * static_cast<int64_t>(24 * n));
}
BENCHMARK(BM_StreamTriad)->Arg(1 << 24)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_StreamSum(benchmark::State& state) {
  const std::size_t n = static_cast<std::size_t>(state.range(0));
  std::vector<double> b(n, 1.0);
  for (auto _ : state) {
    // Four partial sums, so the adds' latency does not bound the loop.
    double s0 = 0.0, s1 = 0.0, s2 = 0.0, s3 = 0.0;
    for (std::size_t i = 0; i + 4 <= n; i += 4) {
      s0 += b[i];
      s1 += b[i + 1];
      s2 += b[i + 2];
      s3 += b[i + 3];
    }
    benchmark::DoNotOptimize(s0 + s1 + s2 + s3);
  }
  state.SetBytesProcessed(static_cast<int64_t>(state.iterations()) * static_cast<int64_t>(8 * n));
}
BENCHMARK(BM_StreamSum)->Arg(1 << 24)->Unit(benchmark::kMillisecond)->UseRealTime();

BENCHMARK_MAIN();
