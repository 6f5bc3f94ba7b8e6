// The CLI contract: exit codes, the `error:` line, the report and its JSON.

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <regex>
#include <sstream>

#include "formpursuit/io/report.hpp"
#include "test_util.hpp"

namespace formpursuit {
namespace {

using test::run_cli;

std::string paper_text() { return test::slurp(test::source_path("data/scenarios/paper-sec4.json")); }

// Writes a variant of the paper scenario with `from` replaced by `to` (which must occur).
std::string write_variant(const std::string& name, const std::string& from, const std::string& to) {
  std::string text = paper_text();
  const auto at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) text.replace(at, from.size(), to);
  const std::string path = "/tmp/formpursuit-cli-" + name + ".json";
  std::ofstream(path) << text;
  return path;
}

void expect_error(const test::CommandResult& r, int code, const std::string& phrase) {
  EXPECT_EQ(r.exit_code, code) << r.err;
  EXPECT_EQ(r.err.rfind("error: ", 0), 0u) << r.err;
  EXPECT_NE(r.err.find(phrase), std::string::npos) << r.err;
  // One line only.
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
}

TEST(Cli, AnalyzeDefaultPrintsPassingPaperReport) {
  const auto r = run_cli("analyze");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("All checks PASS"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("l^4 + 0.25 l^2"), std::string::npos);
  EXPECT_NE(r.out.find("(0, 0, -350)"), std::string::npos);
  EXPECT_EQ(r.out.find("FAIL"), std::string::npos);
}

TEST(Cli, AnalyzeJsonToStdoutIsTheContractsJsonAlone) {
  const auto r = run_cli("analyze --json -");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  for (const char* key : {"scenario", "target_order", "Theta", "F", "are_residual", "assumptions", "laplacian",
                          "L1_eigenvalues", "delta_L1", "mu_theta_bound", "mu_theta_threshold", "mu_eta", "mu_theta",
                          "theta_error_abscissa", "network_abscissa", "consensus_bias", "drones"})
    EXPECT_TRUE(j.contains(key)) << key;
  EXPECT_EQ(j["consensus_bias"], nlohmann::json::parse("[0, 0, -350]"));
  EXPECT_EQ(j["drones"][0]["min_poly"], nlohmann::json::parse("[1, 0, 0.25, 0, 0]"));
  EXPECT_EQ(j["laplacian"].size(), 7u);  // 4 edges and the degrees of drones 2, 3, 4 (drone 1 has none)
  EXPECT_EQ(j["drones"][3]["eigenvalues_nominal"].size(), 24u);
  for (const auto& key : {"spanning_tree", "blind_reachable", "source_components", "unreachable"})
    EXPECT_TRUE(j["assumptions"].contains(key)) << key;
}

TEST(Cli, AnalyzeJsonFileIsWrittenWithTheReport) {
  const std::string path = "/tmp/formpursuit-cli-report.json";
  std::remove(path.c_str());
  const auto r = run_cli("analyze --json " + path);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("All checks PASS"), std::string::npos);
  std::ifstream f(path);
  ASSERT_TRUE(f.good());
  EXPECT_EQ(nlohmann::json::parse(f)["scenario"], "paper-sec4");
}

// An unwritable output is "anything else" (exit 1): the message names the file the user
// gave (not our temporary name) and the system's reason, and nothing is left behind.
TEST(Cli, AnalyzeJsonIntoAMissingDirectoryNamesThePathAndTheReason) {
  const std::string path = "/tmp/formpursuit-no-such-dir/report.json";
  const auto r = run_cli("analyze --json " + path);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_EQ(r.err, "error: cannot write " + path + ": No such file or directory\n");
  EXPECT_FALSE(std::filesystem::exists("/tmp/formpursuit-no-such-dir"));
}

/// Runs the binary with stdout on /dev/full: returns the exit code and stderr.
test::CommandResult run_cli_into_full(const std::string& args) {
  const std::string err = "/tmp/formpursuit-cli-full-" + std::to_string(::getpid()) + ".err";
  const int status = std::system((std::string(FORMPURSUIT_BINARY) + " " + args + " >/dev/full 2>" + err).c_str());
  test::CommandResult r;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.err = test::slurp(err);
  std::remove(err.c_str());
  return r;
}

// Standard output is checked for every command, in main, and where a command writes a whole
// result there ("-", generate without --out).
TEST(Cli, AFullStandardOutputIsAnErrorForEveryCommand) {
  for (const char* args : {"analyze --json -", "analyze", "generate --drones 5 --seers 1", "robust"}) {
    const auto r = run_cli_into_full(args);
    EXPECT_EQ(r.exit_code, 1) << args << ": " << r.err;
    EXPECT_EQ(r.err, "error: cannot write standard output: No space left on device\n") << args;
  }
}

// Counts are refused beyond their documented bounds (core/limits.hpp), before any work.
TEST(Cli, CountsBeyondTheirBoundsAreUsageErrors) {
  expect_error(run_cli("montecarlo --samples 18446744073709551615"), 2, "--samples: expected a whole number 1 .. 100000000");
  expect_error(run_cli("sweep --param mu_theta --from 0 --to 1 --count 1000000000"), 2, "--count: expected a whole number 1 .. 1000000");
  expect_error(run_cli("montecarlo --samples 10 --w-dist uniform:-1e308:1e308"), 2, "overflows");
}

// generate and montecarlo read a seed with the same validator: "-1" does not wrap to 2^64-1.
TEST(Cli, ANegativeSeedIsRefusedByEveryCommand) {
  for (const char* args : {"generate --drones 5 --seers 1 --seed -1", "montecarlo --samples 5 --seed -1"}) {
    const auto r = run_cli(args);
    EXPECT_EQ(r.exit_code, 2) << args << ": " << r.err;
    EXPECT_NE(r.err.find("--seed"), std::string::npos) << r.err;
  }
}

// Two processes on one montecarlo --out: the second exits 1 at once, the first completes.
TEST(Cli, TwoMontecarloRunsOnOneFileDoNotInterleave) {
  const test::TempFile file("cli-lock.csv"), err_file("cli-lock.err");
  const std::string &path = file.path(), &err = err_file.path();
  const std::string bin = FORMPURSUIT_BINARY;
  // The first run holds the file (it is long); the second starts once rows exist.
  const std::string cmd = "timeout -k 10 300 sh -c '" + bin + " montecarlo --samples 50000000 --threads 1 --out " + path +
                          " >/dev/null 2>&1 & pid=$!; i=0; while [ $i -lt 1200 ]; do"
                          " [ \"$(wc -l 2>/dev/null < " + path + " || echo 0)\" -ge 3 ] && break;"
                          " sleep 0.1; i=$((i+1)); done; " + bin + " montecarlo --samples 5 --out " + path + " 2>" + err +
                          "; rc=$?; kill -INT $pid; wait $pid; exit $rc'";
  const int status = std::system(cmd.c_str());
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 1);
  EXPECT_EQ(test::slurp(err), "error: " + path + " is in use by another run\n");
}

TEST(Report, ElidedListKeepsShortListsWholeAndCountsLongOnes) {
  std::vector<std::string> items;
  for (int k = 1; k <= 24; ++k) items.push_back(std::to_string(k));
  std::string whole;
  for (int k = 1; k <= 24; ++k) whole += (k > 1 ? ", " : "") + std::to_string(k);
  EXPECT_EQ(elided_list(items), whole);
  items.push_back("25");
  EXPECT_EQ(elided_list(items), "1, 2, 3, 4, 5, 6, 7, 8, 9, 10, ..., 22, 23, 24, 25 (25 in all; the JSON lists every one)");
  EXPECT_EQ(elided_list({}), "");
}

TEST(Cli, SecondScenarioPassesEveryCheck) {
  const auto r = run_cli("analyze " + test::source_path("data/scenarios/swarm-6.json"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("All checks PASS"), std::string::npos) << r.out;
}

TEST(Cli, WOutsideRobustnessSetIsAFailLineWithExitZero) {
  const auto path = write_variant("unrobust", "\"k_nominal\": 1, \"w\": 0.5", "\"k_nominal\": 1, \"w\": -5");
  const auto r = run_cli("analyze " + path);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("outside the robustness set"), std::string::npos);
  EXPECT_NE(r.out.find("FAIL"), std::string::npos);
}

TEST(Cli, UsageErrorsExitTwo) {
  expect_error(run_cli("analyze --no-such-option"), 2, "no-such-option");
  expect_error(run_cli("frobnicate"), 2, "frobnicate");
  expect_error(run_cli(""), 2, "subcommand");
  expect_error(run_cli("analyze a.json b.json"), 2, "b.json");
}

TEST(Cli, HelpExitsZeroAndTeaches) {
  const auto r = run_cli("analyze --help");
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_NE(r.out.find("--json"), std::string::npos);
  EXPECT_NE(r.out.find("SCENARIO"), std::string::npos);
  EXPECT_EQ(run_cli("--help").exit_code, 0);
}

TEST(Cli, InvalidScenariosExitThree) {
  expect_error(run_cli("analyze /nonexistent/scenario.json"), 3, "/nonexistent/scenario.json");
  expect_error(run_cli("analyze " + write_variant("badkey", "\"gains\": {", "\"gainz\": 1, \"gains\": {")), 3, "gainz");
  expect_error(run_cli("analyze " + write_variant("badphi", "[[0, 0, -0.5], [0, 0, 0], [0.5, 0, 0]]", "[[0, 0, -0.5], [0, 0, 0]]")),
               3, "drones[0] (id 1).formation.Phi");
  expect_error(run_cli("analyze " + write_variant("poles", "-2.1, -2.2]", "-2.1]")), 3, "expected 18 poles");
}

TEST(Cli, InfeasibleDesignsExitFour) {
  // Without 1 -> 3, drone 3 has no in-neighbour: {1} and {3} are both source components.
  expect_error(run_cli("analyze " + write_variant("nospan", "{ \"from\": 1, \"to\": 3, \"weight\": 1 },", "")), 4,
               "Assumption 1");
  // Drone 1 blind and drone 4 the seer: the root 1 (and 3 behind it) is reached by no seer.
  const std::string text = paper_text();
  std::string swapped = text;
  swapped.replace(swapped.find("\"sees_target\": true"), 19, "\"sees_target\": false");
  swapped.replace(swapped.rfind("\"sees_target\": false"), 20, "\"sees_target\": true");
  std::ofstream("/tmp/formpursuit-cli-unreach.json") << swapped;
  expect_error(run_cli("analyze /tmp/formpursuit-cli-unreach.json"), 4, "Assumption 2");
  // An order-2 target with mu_theta far below the exact threshold: theta-error matrix not Hurwitz.
  std::string order2 = test::slurp(test::source_path("data/scenarios/swarm-6.json"));
  const std::regex mu_theta("\"mu_theta\"\\s*:\\s*[0-9.eE+-]+");
  order2 = std::regex_replace(order2, mu_theta, "\"mu_theta\": 0.001");
  std::ofstream("/tmp/formpursuit-cli-mutheta.json") << order2;
  expect_error(run_cli("analyze /tmp/formpursuit-cli-mutheta.json"), 4, "exact threshold");
}

}  // namespace
}  // namespace formpursuit
