// formpursuit_scale: one large generated swarm simulated in memory, lean (docs/performance.md
// section 15). The CLI path (`generate` + `simulate FILE`) keeps the scenario, the design, the
// certificate and the loop's copies of them alive through the integration; this program keeps
// only what CVODE needs there (the pattern of M, KLU's factors, CVODE's vectors, the error
// output rows), so N = 1 000 000 drones (36 M states) fits in this machine's memory.
//
//   formpursuit_scale N [graph window|lattice] [t_end] [rtol] [atol] [klu_ordering 0|1] [check_drones]
//
// Accuracy: A is block lower triangular by drone on these acyclic graphs, so the states of
// drones 1..m and what they read (the exosystem, found by closure over A's rows) form a closed
// subsystem S; its exact solution expm(A_SS t) x_S(0) (dense, m = check_drones) is compared
// with the run's x_S(t_end). Also printed: max|e| at the output times, steps, time per step,
// and the peak RSS (getrusage) with the current RSS after each stage.
#include <malloc.h>
#include <sys/resource.h>

#include <unsupported/Eigen/MatrixFunctions>

#include <algorithm>
#include <chrono>
#include <ctime>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include "formpursuit/design/design.hpp"
#include "formpursuit/loop/closed_loop_system.hpp"
#include "formpursuit/model/generate.hpp"
#include "formpursuit/network/graph.hpp"
#include "formpursuit/ode/integrate.hpp"

namespace {

using formpursuit::SparseMatrixCSR;
using Clock = std::chrono::steady_clock;

double scale_peak_rss_mb() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_maxrss) / 1024.0;
}

double scale_cpu_seconds() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

double scale_current_rss_mb() {
  std::ifstream statm("/proc/self/statm");
  long pages = 0, resident = 0;
  statm >> pages >> resident;
  return static_cast<double>(resident) * 4096.0 / (1024.0 * 1024.0);
}

Clock::time_point scale_start = Clock::now();

void scale_stage(const char* what) {
  const double t = std::chrono::duration<double>(Clock::now() - scale_start).count();
  std::printf("%8.1f s  %-44s rss %9.1f MB  peak %9.1f MB\n", t, what, scale_current_rss_mb(), scale_peak_rss_mb());
  std::fflush(stdout);
}

/// The states of drones 0..m-1 and everything they read (closure over A's rows), sorted.
std::vector<Eigen::Index> scale_closed_set(const SparseMatrixCSR& A, const formpursuit::StateLayout& layout, std::size_t m) {
  std::vector<char> in(static_cast<std::size_t>(A.rows()), 0);
  std::vector<Eigen::Index> stack;
  for (std::size_t i = 0; i < m && i < layout.drones.size(); ++i)
    for (Eigen::Index k = 0; k < 6; ++k) stack.push_back(layout.drones[i].x + k);
  for (Eigen::Index s : stack) in[static_cast<std::size_t>(s)] = 1;
  while (!stack.empty()) {
    const Eigen::Index r = stack.back();
    stack.pop_back();
    for (SparseMatrixCSR::InnerIterator it(A, r); it; ++it)
      if (!in[static_cast<std::size_t>(it.col())]) {
        in[static_cast<std::size_t>(it.col())] = 1;
        stack.push_back(it.col());
      }
  }
  std::vector<Eigen::Index> S;
  for (std::size_t k = 0; k < in.size(); ++k)
    if (in[k]) S.push_back(static_cast<Eigen::Index>(k));
  return S;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace formpursuit;
  if (argc < 2) {
    std::fprintf(stderr, "usage: formpursuit_scale N [window|lattice] [t_end] [rtol] [atol] [klu_ordering] [check_drones]\n");
    return 2;
  }
  GenerateOptions g;
  g.drones = std::atoi(argv[1]);
  g.seers = std::max(1, g.drones / 100);
  g.seed = 1;
  const std::string graph_name = argc > 2 ? argv[2] : "lattice";
  g.graph = graph_name == "window" ? GeneratedGraph::window : GeneratedGraph::lattice;
  const double t_end = argc > 3 ? std::atof(argv[3]) : 1.0;
  CvodeOptions o;
  o.rtol = argc > 4 ? std::atof(argv[4]) : 1e-8;
  o.atol = argc > 5 ? std::atof(argv[5]) : 1e-8;
  o.klu_ordering = argc > 6 ? std::atoi(argv[6]) : 0;
  const std::size_t check = argc > 7 ? static_cast<std::size_t>(std::atoi(argv[7])) : 8;
  std::printf("N = %d, --seers %d, seed 1, graph %s, t_end %g s, rtol %g, atol %g, KLU ordering %s\n", g.drones,
              g.seers, graph_name.c_str(), t_end, o.rtol, o.atol, o.klu_ordering == 0 ? "AMD" : "COLAMD");
  scale_stage("start");

  auto scenario = std::make_unique<Scenario>(generate_scenario(g));
  malloc_trim(0);  // the JSON text and document are gone: return their pages
  scale_stage("generate_scenario (text + parse)");
  auto graph = std::make_unique<GraphAnalysis>(analyze_graph(*scenario));
  scale_stage("analyze_graph");
  auto design = std::make_unique<NetworkDesign>(design_network(*scenario));
  scale_stage("design_network");
  LoopAssembly a = robust_loop_assembly(*scenario, *graph, *design, Coordinates::physical);
  const Eigen::Vector3d eta_c = consensus_bias(*graph, a.physical_layout, a.x0_physical);
  scale_stage("robust_loop_assembly");
  const Eigen::Index n = a.A.rows();
  const Eigen::Index nnz = a.A.nonZeros();
  // Only e is read below: drop the other output rows, the scenario, the graph and the design.
  SparseMatrixCSR E;
  E.swap(a.outputs.e);
  a.outputs = OutputMatrices{};
  design.reset();
  graph.reset();
  scenario.reset();
  // The exact reference on the closed leading subsystem.
  const std::vector<Eigen::Index> S = scale_closed_set(a.A, a.layout, check);
  Eigen::MatrixXd A_SS = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(S.size()), static_cast<Eigen::Index>(S.size()));
  Eigen::VectorXd x0_S(static_cast<Eigen::Index>(S.size()));
  {
    std::vector<Eigen::Index> where(static_cast<std::size_t>(n), -1);
    for (std::size_t k = 0; k < S.size(); ++k) where[static_cast<std::size_t>(S[k])] = static_cast<Eigen::Index>(k);
    for (std::size_t k = 0; k < S.size(); ++k) {
      x0_S(static_cast<Eigen::Index>(k)) = a.x0_physical(S[k]);
      for (SparseMatrixCSR::InnerIterator it(a.A, S[k]); it; ++it)
        A_SS(static_cast<Eigen::Index>(k), where[static_cast<std::size_t>(it.col())]) = it.value();
    }
  }
  const Eigen::VectorXd exact_S = (A_SS * t_end).exp() * x0_S;
  malloc_trim(0);  // give the freed heap back to the system (glibc keeps it otherwise)
  scale_stage("freed all but A, x0, E; exact subsystem");

  auto integrator = make_cvode_integrator(a.A, o);
  SparseMatrixCSR().swap(a.A);  // the integrator keeps A's values in its own pattern
  malloc_trim(0);
  scale_stage("make_cvode_integrator (A freed)");

  const std::vector<double> times{0.0, t_end / 2, t_end};
  std::vector<double> max_e;
  double subsystem_error = 0.0, subsystem_scale = 0.0;
  const auto t0 = Clock::now();
  const double cpu0 = scale_cpu_seconds();
  const IntegrationResult r = integrator->integrate(a.x0_physical, times, [&](std::size_t k, double, const Eigen::Ref<const Eigen::VectorXd>& x) {
    const Eigen::VectorXd e = E * x;
    max_e.push_back(e.cwiseAbs().maxCoeff());
    if (k + 1 == times.size())
      for (std::size_t j = 0; j < S.size(); ++j) {
        subsystem_error = std::max(subsystem_error, std::abs(x(S[j]) - exact_S(static_cast<Eigen::Index>(j))));
        subsystem_scale = std::max(subsystem_scale, std::abs(exact_S(static_cast<Eigen::Index>(j))));
      }
    return true;
  });
  const double seconds = std::chrono::duration<double>(Clock::now() - t0).count();
  const double cpu = scale_cpu_seconds() - cpu0;
  scale_stage("integration");

  const double peak = scale_peak_rss_mb();
  std::printf("states %ld, nonzeros of A %ld (%.1f per drone)\n", static_cast<long>(n), static_cast<long>(nnz),
              static_cast<double>(nnz) / g.drones);
  std::printf("steps %ld, rhs evals %ld, linear setups %ld, newton iterations %ld, error test failures %ld\n",
              r.stats.steps, r.stats.rhs_evals, r.stats.linear_setups, r.stats.nonlinear_iterations,
              r.stats.error_test_failures);
  std::printf("integration %.2f s wall (%.2f s CPU), %.3f ms per step (%.3f ms CPU)\n", seconds, cpu,
              1e3 * seconds / std::max(1L, r.stats.steps), 1e3 * cpu / std::max(1L, r.stats.steps));
  std::printf("max|e| at t = 0, %g, %g: %.6g, %.6g, %.6g m\n", times[1], times[2], max_e.at(0), max_e.size() > 1 ? max_e[1] : 0.0,
              max_e.size() > 2 ? max_e[2] : 0.0);
  std::printf("eta_c* = (%.6f, %.6f, %.6f) m\n", eta_c(0), eta_c(1), eta_c(2));
  std::printf("exact check on drones 1..%zu (%zu states): max |x - expm(A_SS t) x0| = %.3g (relative %.3g)\n", check,
              S.size(), subsystem_error, subsystem_error / subsystem_scale);
  std::printf("peak RSS %.1f MB = %.0f bytes per drone\n", peak, peak * 1024.0 * 1024.0 / g.drones);
  return 0;
}
