// Tests of `generate`: determinism, validity (parses, certifies), and the locality and
// reachability properties the generated graph promises.

#include "formpursuit/generate.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <queue>

#include "formpursuit/certification.hpp"
#include "formpursuit/errors.hpp"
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
  const std::string path = (std::filesystem::temp_directory_path() / "formpursuit-generate-test.json").string();
  std::filesystem::remove(path);
  ASSERT_EQ(test::run_cli("generate --drones 20 --seers 2 --seed 5 --out " + path).exit_code, 0);
  EXPECT_EQ(load_scenario(path).drones.size(), 20u);
  std::filesystem::remove(path);
}

TEST(GenerateCommand, RejectsBadCountsWithExitTwo) {
  for (const char* args : {"generate --drones 0 --seers 1", "generate --drones 5 --seers 6", "generate --drones 5 --seers 0",
                           "generate --seers 1"}) {
    const test::CommandResult r = test::run_cli(args);
    EXPECT_EQ(r.exit_code, 2) << args;
    EXPECT_EQ(r.err.rfind("error: ", 0), 0u) << args;
  }
}

}  // namespace
}  // namespace formpursuit
