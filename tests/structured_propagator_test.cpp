// The structured exact propagator (ode/structured_propagator.hpp) against the dense expm:
// the structure it finds on the loop (sources, axes, topological order), expm(A h) itself and
// 1200-step trajectories on the paper scenario (both coordinate systems) and a generated swarm,
// and matrices with no structure to find (one giant SCC, a cycle through a source's reader).

#include <gtest/gtest.h>

#include <unsupported/Eigen/MatrixFunctions>

#include <random>

#include "formpursuit/loop/closed_loop_system.hpp"
#include "formpursuit/model/generate.hpp"
#include "formpursuit/ode/structured_propagator.hpp"

namespace formpursuit {
namespace {

using Eigen::Index;
using Eigen::MatrixXd;
using Eigen::VectorXd;

ClosedLoopSystem loop_of(const Scenario& s, Coordinates c) {
  return ClosedLoopSystem(s, analyze_graph(s), design_network(s), c);
}

Scenario generated(int drones) {
  GenerateOptions g;
  g.drones = drones;
  g.seers = 1;
  g.seed = 1;
  return generate_scenario(g);
}

/// max_k ||x_k - y_k||_inf / max_k ||y_k||_inf over the 60 s, dt 0.05 grid (the contract's
/// relative error), x from the structured and y from the dense propagator.
double trajectory_error(const SparseMatrixCSR& A, const VectorXd& x0) {
  const std::vector<double> times = output_times(60.0, 0.05);
  std::vector<VectorXd> dense;
  make_exact_integrator(A)->integrate(x0, times, [&](std::size_t, double, const auto& x) {
    dense.emplace_back(x);
    return true;
  });
  double diff = 0.0, ref = 0.0;
  std::size_t k = 0;
  const IntegrationResult r = make_structured_exact_integrator(A)->integrate(x0, times, [&](std::size_t i, double, const auto& x) {
    EXPECT_EQ(i, k);
    diff = std::max(diff, (x - dense[k]).template lpNorm<Eigen::Infinity>());
    ref = std::max(ref, dense[k].template lpNorm<Eigen::Infinity>());
    ++k;
    return true;
  });
  EXPECT_EQ(k, times.size());
  EXPECT_EQ(r.outputs, times.size());
  EXPECT_EQ(r.stats.steps, static_cast<long>(times.size() - 1));
  EXPECT_EQ(r.stats.expm_evaluations, 1);  // every step is dt to rounding: one h
  return diff / ref;
}

/// ||E_structured - expm(A h)||_max / ||expm(A h)||_max.
double matrix_error(const SparseMatrixCSR& A, double h) {
  StructuredPropagator p(A);
  p.select(h);
  const MatrixXd E = (MatrixXd(A) * h).exp();
  return (p.dense() - E).cwiseAbs().maxCoeff() / E.cwiseAbs().maxCoeff();
}

// The paper's physical loop: the formation generators h_i and the target's velocity are the
// sources (the target's position reads its velocity: not autonomous), and the rest falls apart
// into the three axes (every coupling is "kron I3"): 144 = 12 + 3 sources + 3 x (42 drone
// states + the target's position). The largest block is an x or z axis with its inputs:
// 43 + the target velocity + the 8 h states of the x-z rotations.
TEST(StructuredPropagator, FindsTheAxesAndTheSourcesOfThePaperLoop) {
  const ClosedLoopSystem sys = loop_of(paper_scenario(), Coordinates::physical);
  const PropagatorStructure s = PropagatorStructure::of(sys.A());
  ASSERT_EQ(s.subsystems.size(), 3u);
  Index in_subsystems = 0;
  for (const auto& w : s.subsystems) {
    EXPECT_EQ(w.states.size(), 43u);
    in_subsystems += static_cast<Index>(w.states.size());
  }
  Index in_sources = 0;
  for (std::size_t c : s.sources) in_sources += static_cast<Index>(s.components[c].size());
  EXPECT_EQ(in_sources + in_subsystems, 144);
  EXPECT_EQ(s.largest_block(), 52);
  // Topological order: every dependency of a state comes no later than its own SCC.
  std::vector<Index> rank(144);
  for (std::size_t c = 0; c < s.components.size(); ++c)
    for (Index v : s.components[c]) rank[static_cast<std::size_t>(v)] = static_cast<Index>(c);
  for (Index i = 0; i < sys.A().rows(); ++i)
    for (SparseMatrixCSR::InnerIterator it(sys.A(), i); it; ++it)
      EXPECT_LE(rank[static_cast<std::size_t>(it.col())], rank[static_cast<std::size_t>(i)]);
}

// Exact to rounding: the blocks are exponentials of smaller matrices, the comparison's own
// rounding is that of the dense 144 x 144 scaling and squaring (~n eps ||A h|| relative).
// 1e-13 leaves a factor ~5 above what was measured.
TEST(StructuredPropagator, EqualsTheDenseExponentialOnThePaperLoop) {
  for (Coordinates c : {Coordinates::physical, Coordinates::error}) {
    const ClosedLoopSystem sys = loop_of(paper_scenario(), c);
    for (double h : {0.05, 0.5, 3.0}) EXPECT_LT(matrix_error(sys.A(), h), 1e-13) << to_string(c) << " h " << h;
  }
}

// The target: the paper scenario's 1201 outputs within 1e-12 of the dense reference
// (relative, the contract's measure), in both coordinate systems.
TEST(StructuredPropagator, PaperTrajectoryWithin1e12OfTheDenseReference) {
  for (Coordinates c : {Coordinates::physical, Coordinates::error}) {
    const ClosedLoopSystem sys = loop_of(paper_scenario(), c);
    EXPECT_LT(trajectory_error(sys.A(), sys.initial_state()), 1e-12) << to_string(c);
  }
}

TEST(StructuredPropagator, GeneratedSwarmTrajectoryWithin1e12OfTheDenseReference) {
  const ClosedLoopSystem sys = loop_of(generated(8), Coordinates::physical);  // 288 states
  EXPECT_EQ(PropagatorStructure::of(sys.A()).subsystems.size(), 3u);
  EXPECT_LT(matrix_error(sys.A(), 0.05), 1e-13);
  EXPECT_LT(trajectory_error(sys.A(), sys.initial_state()), 1e-12);
}

// No structure to find: a dense random matrix is one SCC, autonomous, so one source and no
// subsystem, and the propagator is the dense exponential.
TEST(StructuredPropagator, DenseMatrixIsOneBlock) {
  std::mt19937 gen(3);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  MatrixXd M(20, 20);
  for (Index i = 0; i < 20; ++i)
    for (Index j = 0; j < 20; ++j) M(i, j) = u(gen);
  const SparseMatrixCSR A = M.sparseView();
  const PropagatorStructure s = PropagatorStructure::of(A);
  EXPECT_EQ(s.components.size(), 1u);
  EXPECT_EQ(s.sources.size(), 1u);
  EXPECT_TRUE(s.subsystems.empty());
  EXPECT_LT(matrix_error(A, 0.3), 1e-13);
}

// A hand-made structure: a source (2-cycle) driving two independent chains, one of which has
// a 3-cycle; explicit zeros in the pattern are no dependency.
TEST(StructuredPropagator, SourcesChainsAndCycles) {
  MatrixXd M = MatrixXd::Zero(8, 8);
  M(0, 1) = 1.0; M(1, 0) = -1.0;                 // source {0, 1}: a rotation
  M(2, 2) = -1.0; M(2, 0) = 0.5;                 // chain A: 2 <- 0
  M(3, 3) = -2.0; M(3, 2) = 1.0;                 //          3 <- 2
  M(4, 5) = 1.0; M(5, 6) = 1.0; M(6, 4) = -3.0;  // chain B: the cycle {4, 5, 6}
  M(4, 1) = 0.25;                                //          fed by the source's state 1 alone
  M(7, 6) = 2.0; M(7, 7) = -0.5;                 //          7 <- 6
  SparseMatrixCSR A = M.sparseView();
  A.coeffRef(3, 6) = 0.0;  // an explicit zero: no coupling of the chains
  A.makeCompressed();
  const PropagatorStructure s = PropagatorStructure::of(A);
  EXPECT_EQ(s.sources.size(), 1u);
  ASSERT_EQ(s.subsystems.size(), 2u);
  EXPECT_EQ(s.subsystems[0].states, (std::vector<Index>{2, 3}));
  EXPECT_EQ(s.subsystems[1].states, (std::vector<Index>{4, 5, 6, 7}));
  // The whole source SCC {0, 1} is an input: state 0 drives the state 1 read.
  EXPECT_EQ(s.subsystems[1].inputs, (std::vector<Index>{0, 1}));
  EXPECT_EQ(s.subsystems[1].column_end, (std::vector<Index>{3, 3, 3, 4}));
  EXPECT_LT(matrix_error(A, 0.7), 1e-14);
  VectorXd x0(8);
  x0 << 1, -2, 3, 0.5, 1, 0, -1, 2;
  EXPECT_LT(trajectory_error(A, x0), 1e-12);
}

TEST(StructuredPropagator, RefusesNonSquareAndApplyWithoutStep) {
  EXPECT_THROW(PropagatorStructure::of(SparseMatrixCSR(3, 4)), std::invalid_argument);
  StructuredPropagator p(SparseMatrixCSR(MatrixXd::Identity(2, 2).sparseView()));
  VectorXd x = VectorXd::Ones(2), y(2);
  EXPECT_THROW(p.apply(x, y), std::logic_error);
  EXPECT_TRUE(p.select(1.0));
  EXPECT_FALSE(p.select(1.0));
  p.apply(x, y);
  EXPECT_NEAR(y(0), std::exp(1.0), 1e-15);
}

}  // namespace
}  // namespace formpursuit
