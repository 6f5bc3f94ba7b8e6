// Properties of the graph analysis: Laplacian, partition, assumptions, spectrum, nu.

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>

#include "formpursuit/network/graph.hpp"
#include "test_util.hpp"

namespace formpursuit {
namespace {

TEST(Graph, PaperLaplacianAndL1MatchModelSection7) {
  const Scenario s = paper_scenario();
  const GraphAnalysis g = analyze_graph(s);
  Eigen::MatrixXd L(4, 4);
  L << 0, 0, 0, 0, -1, 2, 0, -1, -1, 0, 1, 0, 0, 0, -1, 1;
  EXPECT_EQ(Eigen::MatrixXd(g.L), L);
  Eigen::MatrixXd L1(3, 3);
  L1 << 2, 0, -1, 0, 1, 0, 0, -1, 1;
  EXPECT_EQ(Eigen::MatrixXd(g.L1), L1);
  EXPECT_EQ(Eigen::MatrixXd(g.L2), Eigen::Vector3d(-1, -1, 0));
  EXPECT_EQ(g.seers, std::vector<int>{0});
  EXPECT_EQ(g.blind, (std::vector<int>{1, 2, 3}));
}

TEST(Graph, PaperSpectrumDeltaAndAssumptions) {
  const GraphAnalysis g = analyze_graph(paper_scenario());
  ASSERT_EQ(g.L1_eigenvalues.size(), 3u);
  // L1 is triangular after the SCC permutation here: the eigenvalues are exact integers.
  EXPECT_EQ(g.L1_eigenvalues[0], std::complex<double>(1, 0));
  EXPECT_EQ(g.L1_eigenvalues[1], std::complex<double>(1, 0));
  EXPECT_EQ(g.L1_eigenvalues[2], std::complex<double>(2, 0));
  EXPECT_DOUBLE_EQ(g.delta_L1, 1.0);
  EXPECT_TRUE(g.spanning_tree);
  EXPECT_TRUE(g.blind_reachable);
  ASSERT_EQ(g.source_components.size(), 1u);
  EXPECT_EQ(g.source_components[0], std::vector<int>{1});
  // Drone 1 has no in-neighbour: nu = e_1.
  EXPECT_EQ(g.nu, Eigen::Vector4d(1, 0, 0, 0));
}

TEST(Graph, LeftNullVectorAnnihilatesLaplacianOnCycle) {
  const Scenario s = test::load_data_scenario("swarm-6.json");
  const GraphAnalysis g = analyze_graph(s);
  ASSERT_TRUE(g.spanning_tree);
  const Eigen::VectorXd residual = Eigen::MatrixXd(g.L).transpose() * g.nu;
  // nu comes from a dense LU kernel of a small block: rounding-level residual.
  EXPECT_LT(residual.lpNorm<Eigen::Infinity>(), 1e-14);
  EXPECT_NEAR(g.nu.sum(), 1.0, 1e-15);
  EXPECT_GE(g.nu.minCoeff(), 0.0);
}

TEST(Graph, BlockSpectrumEqualsDenseSpectrum) {
  const Scenario s = test::load_data_scenario("swarm-6.json");
  const GraphAnalysis g = analyze_graph(s);
  Eigen::EigenSolver<Eigen::MatrixXd> dense(Eigen::MatrixXd(g.L1), false);
  ASSERT_EQ(static_cast<Eigen::Index>(g.L1_eigenvalues.size()), dense.eigenvalues().size());
  for (Eigen::Index k = 0; k < dense.eigenvalues().size(); ++k) {
    double nearest = 1e300;
    for (const auto& l : g.L1_eigenvalues) nearest = std::min(nearest, std::abs(l - dense.eigenvalues()(k)));
    // Both are backward-stable eigenvalue computations of well-conditioned small matrices.
    EXPECT_LT(nearest, 1e-12);
  }
}

// n drones (ids 1..n, drone 1 the only seer) joined by the given links.
Scenario swarm_with_edges(int n, std::vector<Edge> edges) {
  Scenario s = test::generated_scenario(n, 1, 1);
  s.edges = std::move(edges);
  return s;
}

std::vector<double> sorted_real_parts(const std::vector<std::complex<double>>& eig) {
  std::vector<double> re;
  for (const auto& l : eig) re.push_back(l.real());
  std::sort(re.begin(), re.end());
  return re;
}

// An undirected path 1 - 2 - ... - n is one strongly connected component with a symmetric
// Laplacian (the symmetric solver's path): L's eigenvalues are 2 - 2 cos(k pi / n),
// k = 0..n-1, and L1 (drones 2..n: tridiag(-1, 2, -1) with a last diagonal entry 1) has
// 2 - 2 cos((2k - 1) pi / (2n - 1)), k = 1..n-1. Being symmetric, nu is uniform.
TEST(Graph, UndirectedPathSpectrumMatchesTheClosedForms) {
  const int n = 300;
  std::vector<Edge> edges;
  for (int i = 1; i < n; ++i) {
    edges.push_back({i, i + 1, 1.0});
    edges.push_back({i + 1, i, 1.0});
  }
  const GraphAnalysis g = analyze_graph(swarm_with_edges(n, edges));
  ASSERT_EQ(g.L_eigenvalues.size(), static_cast<std::size_t>(n));
  ASSERT_EQ(g.L1_eigenvalues.size(), static_cast<std::size_t>(n - 1));
  const double pi = std::acos(-1.0);
  std::vector<double> expected_L, expected_L1;
  for (int k = 0; k < n; ++k) expected_L.push_back(2.0 - 2.0 * std::cos(k * pi / n));
  for (int k = 1; k < n; ++k) expected_L1.push_back(2.0 - 2.0 * std::cos((2 * k - 1) * pi / (2 * n - 1)));
  std::sort(expected_L.begin(), expected_L.end());
  std::sort(expected_L1.begin(), expected_L1.end());
  const std::vector<double> L = sorted_real_parts(g.L_eigenvalues), L1 = sorted_real_parts(g.L1_eigenvalues);
  // Symmetric QR is backward stable: each eigenvalue is off by O(n eps ||L||) = O(1e-13).
  for (int k = 0; k < n; ++k) EXPECT_NEAR(L[static_cast<std::size_t>(k)], expected_L[static_cast<std::size_t>(k)], 1e-12);
  for (int k = 0; k < n - 1; ++k)
    EXPECT_NEAR(L1[static_cast<std::size_t>(k)], expected_L1[static_cast<std::size_t>(k)], 1e-12);
  for (const auto& l : g.L_eigenvalues) EXPECT_EQ(l.imag(), 0.0);
  EXPECT_NEAR(g.delta_L1, expected_L1.front(), 1e-12);
  // nu = 1/n: the sparse LU solve of an M-matrix system, rounding level.
  EXPECT_LT((g.nu - Eigen::VectorXd::Constant(n, 1.0 / n)).lpNorm<Eigen::Infinity>(), 1e-14);
}

// A directed ring of m > 75 drones is a non-symmetric component (LAPACK's multishift QR
// with early deflation): L = I - P, eigenvalues 1 - exp(2 pi i k / m). Fed by a seer
// 1 -> 2, the ring 2 -> 3 -> ... -> m+1 -> 2 is L1 (1 added at drone 2's diagonal), and
// {1} is the source component: nu = e_1.
TEST(Graph, DirectedRingSpectrumMatchesTheRootsOfUnity) {
  const int m = 120;  // ring length
  std::vector<Edge> edges{{1, 2, 1.0}};
  for (int k = 0; k < m; ++k) edges.push_back({2 + k, 2 + (k + 1) % m, 1.0});
  const GraphAnalysis g = analyze_graph(swarm_with_edges(m + 1, edges));
  ASSERT_EQ(g.L1_eigenvalues.size(), static_cast<std::size_t>(m));
  // The bare ring of m drones (drone 1 on it): its whole L is I - P.
  const GraphAnalysis ring = analyze_graph(swarm_with_edges(m, [&] {
    std::vector<Edge> e;
    for (int k = 0; k < m; ++k) e.push_back({1 + k, 1 + (k + 1) % m, 1.0});
    return e;
  }()));
  const double pi = std::acos(-1.0);
  for (int k = 0; k < m; ++k) {
    const std::complex<double> expected = 1.0 - std::polar(1.0, 2.0 * pi * k / m);
    double nearest = 1e300;
    for (const auto& l : ring.L_eigenvalues) nearest = std::min(nearest, std::abs(l - expected));
    // I - P is normal, so its eigenvalues are perfectly conditioned: O(m eps) error.
    EXPECT_LT(nearest, 1e-12) << "k = " << k;
  }
  // On the unweighted ring the left null vector is uniform.
  EXPECT_LT((ring.nu - Eigen::VectorXd::Constant(m, 1.0 / m)).lpNorm<Eigen::Infinity>(), 1e-14);
  // The fed ring: every eigenvalue of L1 has a positive real part (Assumption 2), and the
  // spectrum agrees with Eigen's dense solver on the same matrix.
  EXPECT_GT(g.delta_L1, 0.0);
  EXPECT_EQ(g.nu, (Eigen::VectorXd::Unit(m + 1, 0)));
  Eigen::EigenSolver<Eigen::MatrixXd> dense(Eigen::MatrixXd(g.L1), false);
  for (Eigen::Index k = 0; k < dense.eigenvalues().size(); ++k) {
    double nearest = 1e300;
    for (const auto& l : g.L1_eigenvalues) nearest = std::min(nearest, std::abs(l - dense.eigenvalues()(k)));
    // L1 is a perturbation of a normal matrix by a rank one term of norm 1: eigenvalue
    // condition numbers stay small; two backward-stable solvers agree to ~1e-10.
    EXPECT_LT(nearest, 1e-10) << "k = " << k;
  }
}

// A weighted, strongly connected (non-symmetric) swarm: nu from the sparse solve annihilates
// L, sums to 1 and is positive (Perron-Frobenius for an irreducible Laplacian).
TEST(Graph, SparseConsensusWeightsAnnihilateAWeightedCyclicLaplacian) {
  const int n = 400;
  std::vector<Edge> edges;
  for (int i = 1; i <= n; ++i) {
    edges.push_back({i, i % n + 1, 1.0 + 0.5 * (i % 3)});
    if (i % 7 == 0) edges.push_back({i, (i + 10) % n + 1, 0.25});
  }
  const GraphAnalysis g = analyze_graph(swarm_with_edges(n, edges));
  ASSERT_TRUE(g.spanning_tree);
  ASSERT_EQ(g.source_components.size(), 1u);
  ASSERT_EQ(g.source_components[0].size(), static_cast<std::size_t>(n));
  const Eigen::VectorXd residual = Eigen::MatrixXd(g.L).transpose() * g.nu;
  // Entries of nu are ~1/n and ||L|| ~ 4: rounding leaves ~1e-17 per entry.
  EXPECT_LT(residual.lpNorm<Eigen::Infinity>(), 1e-14);
  EXPECT_NEAR(g.nu.sum(), 1.0, 1e-13);
  EXPECT_GT(g.nu.minCoeff(), 0.0);
}

TEST(Graph, TwoSourceComponentsBreakAssumption1) {
  Scenario s = paper_scenario();
  s.edges = {{1, 2, 1.0}, {3, 4, 1.0}};  // {1} and {3} are both sources
  const GraphAnalysis g = analyze_graph(s);
  EXPECT_FALSE(g.spanning_tree);
  EXPECT_EQ(g.source_components, (std::vector<std::vector<int>>{{1}, {3}}));
  EXPECT_THROW(require_assumptions(g), DesignError);
}

TEST(Graph, UnreachableBlindDroneBreaksAssumption2) {
  Scenario s = paper_scenario();
  // 3 -> 1 and 3 -> 4: a spanning tree rooted at blind drone 3, whom no seer reaches.
  s.edges = {{3, 1, 1.0}, {1, 2, 1.0}, {3, 4, 1.0}};
  const GraphAnalysis g = analyze_graph(s);
  EXPECT_TRUE(g.spanning_tree);
  EXPECT_FALSE(g.blind_reachable);
  EXPECT_EQ(g.unreachable, (std::vector<int>{3, 4}));
  try {
    require_assumptions(g);
    FAIL() << "expected DesignError";
  } catch (const DesignError& e) {
    EXPECT_NE(std::string(e.what()).find("Assumption 2"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("3, 4"), std::string::npos);
  }
}

TEST(Graph, TarjanOrdersSourcesFirstOnLongChain) {
  // A 20000-drone chain would overflow a recursive Tarjan's stack; ours is iterative.
  const int n = 20000;
  std::vector<Eigen::Triplet<double>> arcs;
  for (int i = 1; i < n; ++i) arcs.emplace_back(i, i - 1, 1.0);
  const auto sccs = strongly_connected_components(n, arcs);
  ASSERT_EQ(static_cast<int>(sccs.size()), n);
  EXPECT_EQ(sccs.front(), std::vector<int>{0});
  EXPECT_EQ(sccs.back(), std::vector<int>{n - 1});
}

}  // namespace
}  // namespace formpursuit
