// Tests of `generate`: determinism, validity (parses, certifies), and the locality and
// reachability properties the generated graph promises.

#include "formpursuit/model/generate.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <queue>

#include "formpursuit/certify/certification.hpp"
#include "formpursuit/core/errors.hpp"
#include "test_util.hpp"

namespace formpursuit {
namespace {

GenerateOptions options(int n, int s, std::uint64_t seed) {
  GenerateOptions o;
  o.drones = n;
  o.seers = s;
  o.seed = seed;
  return o;
}

TEST(Generate, SameSeedGivesSameBytesAndOtherSeedDiffers) {
  const std::string a = generate_scenario_text(options(60, 4, 7));
  EXPECT_EQ(a, generate_scenario_text(options(60, 4, 7)));
  EXPECT_NE(a, generate_scenario_text(options(60, 4, 8)));
}

TEST(Generate, SplitMix64MatchesTheReferenceSequence) {
  // First outputs of the reference splitmix64.c (Vigna) for seed 0.
  SplitMix64 rng(0);
  EXPECT_EQ(rng.next(), 0xe220a8397b1dcdafULL);
  EXPECT_EQ(rng.next(), 0x6e789e6aa1b965f4ULL);
}

TEST(Generate, FiftyDroneScenarioCertifiesWithEveryWInsideItsRobustnessSet) {
  const Scenario s = generate_scenario(options(50, 5, 1));
  ASSERT_EQ(s.drones.size(), 50u);
  const NetworkCertificate c = certify_network(s);  // throws DesignError if infeasible
  EXPECT_TRUE(c.graph.spanning_tree);
  EXPECT_TRUE(c.graph.blind_reachable);
  EXPECT_TRUE(c.all_robust());
  EXPECT_LT(c.network_abscissa, 0.0);
}

TEST(Generate, GraphIsLocalWithBoundedInDegreeAndEveryBlindDroneReachable) {
  const GenerateOptions o = options(500, 7, 3);
  const Scenario s = generate_scenario(o);
  std::vector<int> in_degree(501, 0);
  std::vector<std::vector<int>> out(501);
  for (const Edge& e : s.edges) {
    EXPECT_LT(e.from, e.to);
    EXPECT_GE(e.from, e.to - o.window);
    ++in_degree[static_cast<std::size_t>(e.to)];
    out[static_cast<std::size_t>(e.from)].push_back(e.to);
  }
  int seers = 0;
  std::queue<int> frontier;
  std::vector<bool> reached(501, false);
  for (const Drone& d : s.drones) {
    EXPECT_LE(in_degree[static_cast<std::size_t>(d.id)], o.max_in_degree);
    EXPECT_GE(in_degree[static_cast<std::size_t>(d.id)], d.id == 1 ? 0 : 1);
    if (d.sees_target) {
      ++seers;
      frontier.push(d.id);
      reached[static_cast<std::size_t>(d.id)] = true;
    }
    EXPECT_LE(std::abs(d.w), o.w_fraction * d.k_nominal);
  }
  EXPECT_EQ(seers, o.seers);
  EXPECT_TRUE(s.drones.front().sees_target);
  while (!frontier.empty()) {
    const int i = frontier.front();
    frontier.pop();
    for (int j : out[static_cast<std::size_t>(i)]) {
      if (reached[static_cast<std::size_t>(j)]) continue;
      reached[static_cast<std::size_t>(j)] = true;
      frontier.push(j);
    }
  }
  for (int id = 1; id <= 500; ++id) EXPECT_TRUE(reached[static_cast<std::size_t>(id)]) << "drone " << id;
}

/// Hop depth of every drone from drone 1 (the only source) along the edges, by BFS.
std::vector<int> depth_from_root(const Scenario& s) {
  const std::size_t n = s.drones.size();
  std::vector<std::vector<int>> out(n + 1);
  for (const Edge& e : s.edges) out[static_cast<std::size_t>(e.from)].push_back(e.to);
  std::vector<int> depth(n + 1, -1);
  std::queue<int> frontier;
  depth[1] = 0;
  frontier.push(1);
  while (!frontier.empty()) {
    const int i = frontier.front();
    frontier.pop();
    for (int j : out[static_cast<std::size_t>(i)])
      if (depth[static_cast<std::size_t>(j)] < 0) {
        depth[static_cast<std::size_t>(j)] = depth[static_cast<std::size_t>(i)] + 1;
        frontier.push(j);
      }
  }
  return depth;
}

// N = 1000 is a 10 x 10 x 10 lattice: every drone's in-neighbours are its lower lattice
// neighbours (ids 1, 10 and 100 below, 10 m away), the depth is exactly the lattice's
// Manhattan distance from the corner (at most 27), and the offsets are the centred points.
TEST(Generate, LatticeGraphHearsSpatialNeighboursAndHasCubeRootDepth) {
  GenerateOptions o = options(1000, 10, 2);
  o.graph = GeneratedGraph::lattice;
  const Scenario s = generate_scenario(o);
  std::vector<int> in_degree(1001, 0);
  for (const Edge& e : s.edges) {
    const int gap = e.to - e.from;
    EXPECT_TRUE(gap == 1 || gap == 10 || gap == 100) << e.from << " -> " << e.to;
    const Eigen::Vector3d d = s.drones[static_cast<std::size_t>(e.to - 1)].formation.h0 -
                              s.drones[static_cast<std::size_t>(e.from - 1)].formation.h0;
    EXPECT_DOUBLE_EQ(d.norm(), 10.0) << e.from << " -> " << e.to;
    ++in_degree[static_cast<std::size_t>(e.to)];
  }
  const std::vector<int> depth = depth_from_root(s);
  for (int id = 1; id <= 1000; ++id) {
    const int q = id - 1, manhattan = q % 10 + (q / 10) % 10 + q / 100;
    EXPECT_EQ(depth[static_cast<std::size_t>(id)], manhattan) << "drone " << id;
    EXPECT_EQ(in_degree[static_cast<std::size_t>(id)], (q % 10 > 0) + ((q / 10) % 10 > 0) + (q / 100 > 0));
  }
  EXPECT_EQ(s.drones.front().formation.h0, Eigen::Vector3d(-45, -45, -45));
  EXPECT_EQ(s.drones.back().formation.h0, Eigen::Vector3d(45, 45, 45));
  // The window graph of the same size is two orders of magnitude deeper.
  const std::vector<int> window_depth = depth_from_root(generate_scenario(options(1000, 10, 2)));
  EXPECT_GT(*std::max_element(window_depth.begin() + 1, window_depth.end()), 200);
}

TEST(Generate, LatticeScenarioOfAnyCountCertifies) {
  for (int n : {2, 9, 30}) {  // partial lattices: the last layer is incomplete
    GenerateOptions o = options(n, 2, 4);
    o.graph = GeneratedGraph::lattice;
    const NetworkCertificate c = certify_network(generate_scenario(o));
    EXPECT_TRUE(c.graph.spanning_tree && c.graph.blind_reachable) << n;
    EXPECT_LT(c.network_abscissa, 0.0) << n;
  }
}

// Two-way links: every arc has its reverse, so the swarm is one strongly connected source
// component, L is symmetric, and the design still certifies (L1's eigenvalues are real and
// positive, the case the theory covers best).
TEST(Generate, UndirectedGraphIsOneSymmetricComponentAndCertifies) {
  for (GeneratedGraph graph : {GeneratedGraph::window, GeneratedGraph::lattice}) {
    GenerateOptions o = options(30, 2, 4);
    o.graph = graph;
    o.undirected = true;
    const Scenario s = generate_scenario(o);
    const NetworkCertificate c = certify_network(s);
    ASSERT_EQ(c.graph.source_components.size(), 1u) << to_string(graph);
    EXPECT_EQ(c.graph.source_components[0].size(), 30u) << to_string(graph);
    EXPECT_EQ(Eigen::MatrixXd(c.graph.L), Eigen::MatrixXd(c.graph.L).transpose()) << to_string(graph);
    EXPECT_TRUE(c.graph.blind_reachable) << to_string(graph);
    EXPECT_GT(c.graph.delta_L1, 0.0) << to_string(graph);
    EXPECT_LT(c.network_abscissa, 0.0) << to_string(graph);
    // The directed scenario's arcs, each with its reverse right after it.
    o.undirected = false;
    const Scenario directed = generate_scenario(o);
    ASSERT_EQ(s.edges.size(), 2 * directed.edges.size()) << to_string(graph);
    for (std::size_t k = 0; k < directed.edges.size(); ++k) {
      EXPECT_EQ(s.edges[2 * k].from, directed.edges[k].from);
      EXPECT_EQ(s.edges[2 * k + 1].from, directed.edges[k].to);
      EXPECT_EQ(s.edges[2 * k + 1].to, directed.edges[k].from);
    }
  }
}

TEST(Generate, InvalidCountsAreUsageErrors) {
  EXPECT_THROW(generate_scenario_text(options(0, 1, 1)), UsageError);
  EXPECT_THROW(generate_scenario_text(options(5, 0, 1)), UsageError);
  EXPECT_THROW(generate_scenario_text(options(5, 6, 1)), UsageError);
}

TEST(Generate, SingleDroneScenarioIsValid) {
  const Scenario s = generate_scenario(options(1, 1, 1));
  EXPECT_EQ(s.drones.size(), 1u);
  EXPECT_TRUE(s.edges.empty());
}

TEST(GenerateCommand, WritesTheLibrarysTextToStdoutOrAtomicallyToAFile) {
  const test::CommandResult r = test::run_cli("generate --drones 20 --seers 2 --seed 5");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.out, generate_scenario_text(options(20, 2, 5)));
  GenerateOptions lattice = options(20, 2, 5);
  lattice.graph = GeneratedGraph::lattice;
  EXPECT_EQ(test::run_cli("generate --drones 20 --seers 2 --seed 5 --graph lattice").out,
            generate_scenario_text(lattice));
  lattice.undirected = true;
  EXPECT_EQ(test::run_cli("generate --drones 20 --seers 2 --seed 5 --graph lattice --undirected").out,
            generate_scenario_text(lattice));
  const std::string path = (std::filesystem::temp_directory_path() / "formpursuit-generate-test.json").string();
  std::filesystem::remove(path);
  ASSERT_EQ(test::run_cli("generate --drones 20 --seers 2 --seed 5 --out " + path).exit_code, 0);
  EXPECT_EQ(load_scenario(path).drones.size(), 20u);
  std::filesystem::remove(path);
}

TEST(GenerateCommand, RejectsBadCountsWithExitTwo) {
  for (const char* args : {"generate --drones 0 --seers 1", "generate --drones 5 --seers 6", "generate --drones 5 --seers 0",
                           "generate --seers 1", "generate --drones 5 --seers 1 --graph ring",
                           "generate --drones 1000001 --seers 1"}) {
    const test::CommandResult r = test::run_cli(args);
    EXPECT_EQ(r.exit_code, 2) << args;
    EXPECT_EQ(r.err.rfind("error: ", 0), 0u) << args;
  }
}

}  // namespace
}  // namespace formpursuit
