// Properties of the graph analysis: Laplacian, partition, assumptions, spectrum, nu.

#include <gtest/gtest.h>

#include "formpursuit/graph.hpp"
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
