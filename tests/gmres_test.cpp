// The GMRES linear solver: its block preconditioner (what it keeps, that it solves with what
// it keeps) and CVODE + GMRES against the exact solution on a network with cycles.

#include <gtest/gtest.h>

#include "ode/block_preconditioner.hpp"
#include "formpursuit/certify/certification.hpp"
#include "formpursuit/loop/closed_loop_system.hpp"
#include "formpursuit/model/generate.hpp"
#include "formpursuit/run/simulation.hpp"
#include "test_util.hpp"

namespace formpursuit {
namespace {

using Eigen::Index;
using Eigen::MatrixXd;
using Eigen::VectorXd;

struct Loop {
  Scenario scenario;
  NetworkCertificate cert;
  ClosedLoopSystem system;
  explicit Loop(Scenario s)
      : scenario(std::move(s)),
        cert(certify_network(scenario)),
        system(scenario, cert.graph, cert.design, Coordinates::physical) {}
};

// The dense matrix the preconditioner should factor: I - gamma A with A(i, j) kept when
// group[j] <= group[i].
MatrixXd kept_dense(const SparseMatrixCSR& A, const std::vector<int>& group, double gamma) {
  MatrixXd P = MatrixXd::Identity(A.rows(), A.cols());
  for (Index i = 0; i < A.rows(); ++i)
    for (SparseMatrixCSR::InnerIterator it(A, i); it; ++it)
      if (group[static_cast<std::size_t>(it.col())] <= group[static_cast<std::size_t>(i)]) P(i, it.col()) -= gamma * it.value();
  return P;
}

// The paper's graph is acyclic (drone 2 hears 4, so not in id order): in the topological
// ranks every coupling goes from a lower rank to a higher one (or from the exosystem),
// nothing is dropped and P = M, solved to rounding.
TEST(BlockPreconditioner, KeepsEverythingOnAnAcyclicNetwork) {
  const Loop p(paper_scenario());
  const std::vector<int> group = state_groups(p.system.layout(), p.cert.graph);
  detail::BlockPreconditioner P(p.system.A(), group);
  EXPECT_EQ(P.dropped(), 0);
  const double gamma = 0.02;
  P.setup(gamma);
  const VectorXd r = VectorXd::LinSpaced(p.system.dim(), -1.0, 2.0);
  VectorXd z(r.size());
  P.solve(r.data(), z.data());
  const MatrixXd M = MatrixXd::Identity(r.size(), r.size()) - gamma * MatrixXd(p.system.A());
  // M is well conditioned at this gamma (||gamma A|| ~ 2): residual at rounding level.
  EXPECT_LT((M * z - r).lpNorm<Eigen::Infinity>(), 1e-12);
}

// swarm-6 has a cycle: the back couplings are dropped, and what is solved is exactly the
// kept block lower triangular matrix (so refactorising at a new gamma is exact too).
TEST(BlockPreconditioner, SolvesTheKeptBlockTriangularPartOnACyclicNetwork) {
  const Loop p(test::load_data_scenario("swarm-6.json"));
  const std::vector<int> group = state_groups(p.system.layout(), p.cert.graph);
  detail::BlockPreconditioner P(p.system.A(), group);
  EXPECT_GT(P.dropped(), 0);
  const VectorXd r = VectorXd::LinSpaced(p.system.dim(), 3.0, -1.0);
  for (double gamma : {0.01, 0.05}) {
    P.setup(gamma);
    VectorXd z = r;
    P.solve(z.data(), z.data());  // in place
    EXPECT_LT((kept_dense(p.system.A(), group, gamma) * z - r).lpNorm<Eigen::Infinity>(), 1e-11) << gamma;
  }
  EXPECT_EQ(P.factorisations(), 2);
}

TEST(StateGroups, EveryDroneOwnsItsBlocksAndTheExosystemIsShared) {
  const Loop p(paper_scenario());
  const StateLayout& s = p.system.layout();
  const std::vector<int> group = state_groups(s, p.cert.graph);
  ASSERT_EQ(static_cast<Index>(group.size()), s.dim);
  for (Index k = 0; k < s.v0_dim; ++k) EXPECT_EQ(group[static_cast<std::size_t>(s.v0 + k)], -1);
  // Topological ranks of drones 1..4 (1 -> 3 -> 4 -> 2, 1 -> 2): 0, 3, 1, 2.
  const int rank[] = {0, 3, 1, 2};
  for (std::size_t i = 0; i < s.drones.size(); ++i) {
    EXPECT_EQ(group[static_cast<std::size_t>(s.drones[i].x)], rank[i]) << i;
    EXPECT_EQ(group[static_cast<std::size_t>(s.drones[i].z + s.drones[i].z_dim - 1)], rank[i]) << i;
  }
  EXPECT_EQ(std::count(group.begin(), group.end(), -1), s.v0_dim);  // nothing else unowned
}

// An undirected lattice (every link two-way, one strongly connected swarm): CVODE BDF with
// GMRES reproduces the exact solution as KLU does, at the same tolerance.
TEST(GmresSimulation, UndirectedSwarmMatchesTheExactSolution) {
  GenerateOptions g;
  g.drones = 8;
  g.seers = 2;
  g.graph = GeneratedGraph::lattice;
  g.undirected = true;
  const Scenario s = generate_scenario(g);
  SimulationOptions o = SimulationOptions::from_settings(s.simulation);
  o.t_end = 20.0;
  o.dt = 0.5;
  o.rtol = o.atol = 1e-10;
  o.method = SimulationMethod::bdf;
  o.verify = true;
  for (LinearSolverKind solver : {LinearSolverKind::klu, LinearSolverKind::gmres}) {
    o.linear_solver = solver;
    const SimulationSummary r = simulate(s, o);
    ASSERT_TRUE(r.verification.has_value());
    // rtol 1e-10 over 20 s of a stable loop: global error ~1e-8 relative, as for KLU.
    EXPECT_LT(r.verification->relative_error, 1e-7) << to_string(solver);
    if (solver == LinearSolverKind::gmres) {
      EXPECT_EQ(r.integrator, "cvode-bdf-gmres");
      EXPECT_GT(r.stats.linear_iterations, 0);
      EXPECT_EQ(r.stats.linear_failures, 0);
    }
  }
}

// The sampled-data law re-initialises CVODE at every sample; GMRES goes with it.
TEST(GmresSimulation, SampledRunMatchesTheExactSampledPropagation) {
  SimulationOptions o = SimulationOptions::from_settings(paper_scenario().simulation);
  o.t_end = 2.0;
  o.sample_period = 0.01;
  o.method = SimulationMethod::bdf;
  o.linear_solver = LinearSolverKind::gmres;
  o.verify = true;
  const SimulationSummary r = simulate(paper_scenario(), o);
  EXPECT_EQ(r.integrator, "sampled-cvode-bdf-gmres");
  ASSERT_TRUE(r.verification.has_value());
  // rtol 1e-10 over 200 re-initialised periods: ~1e-8 relative, as with KLU (measured 1.1e-8 at 10 s).
  EXPECT_LT(r.verification->relative_error, 1e-7);
}

TEST(GmresSimulation, ExpmWithGmresIsAUsageErrorAndAutoTakesCvode) {
  const test::CommandResult bad = test::run_cli("simulate --method expm --linear-solver gmres --t-end 1");
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_NE(bad.err.find("--linear-solver gmres"), std::string::npos) << bad.err;
  const test::CommandResult r = test::run_cli("simulate --linear-solver gmres --t-end 5");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("integrator: cvode-bdf-gmres"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("gmres iterations"), std::string::npos) << r.out;
}

}  // namespace
}  // namespace formpursuit
