// Golden files: `analyze`'s text and JSON on the paper scenario (also with --sample-period)
// and on swarm-6, byte for byte, from the library calls and from the binary. A deliberate
// change of the report is made by regenerating them (FORMPURSUIT_UPDATE_GOLDEN=1 ctest -R
// Golden) and listing the change in docs/CHANGES.md; any other difference is a regression.

#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <optional>
#include <sstream>
#include <string>

#include "formpursuit/io/report.hpp"
#include "formpursuit/run/analysis.hpp"
#include "test_util.hpp"

namespace formpursuit {
namespace {

struct GoldenCase {
  const char* name;      ///< tests/golden/<name>.txt and .json
  const char* scenario;  ///< data/scenarios/<scenario>, "" for the embedded paper scenario
  std::optional<double> sample_period;
  const char* cli_args;  ///< the same request on the command line
};

const GoldenCase kCases[] = {
    {"analyze-paper", "", std::nullopt, "analyze"},
    {"analyze-paper-T0.01", "", 0.01, "analyze --sample-period 0.01"},
    {"analyze-swarm-6", "swarm-6.json", std::nullopt, "analyze data/scenarios/swarm-6.json"},
};

std::string golden_path(const std::string& file) { return test::source_path("tests/golden/" + file); }

using test::slurp;

/// Compares with the golden file, or rewrites it when FORMPURSUIT_UPDATE_GOLDEN is set.
void expect_golden(const std::string& file, const std::string& actual) {
  if (std::getenv("FORMPURSUIT_UPDATE_GOLDEN")) {
    std::ofstream(golden_path(file), std::ios::binary) << actual;
    return;
  }
  const std::string expected = slurp(golden_path(file));
  ASSERT_FALSE(expected.empty()) << "missing golden file tests/golden/" << file;
  EXPECT_EQ(actual, expected) << "differs from tests/golden/" << file;
}

Scenario load(const GoldenCase& c) {
  return std::string(c.scenario).empty() ? paper_scenario() : test::load_data_scenario(c.scenario);
}

class Golden : public ::testing::TestWithParam<GoldenCase> {};

TEST_P(Golden, LibraryTextAndJsonMatchTheGoldenFiles) {
  const GoldenCase& c = GetParam();
  const Scenario scenario = load(c);
  AnalysisOptions options;
  options.sample_period = c.sample_period;
  const Analysis analysis = analyze(scenario, options);
  std::ostringstream text;
  write_report_text(text, scenario, analysis);
  expect_golden(std::string(c.name) + ".txt", text.str());
  expect_golden(std::string(c.name) + ".json", report_json(scenario, analysis).dump(2) + "\n");
}

TEST_P(Golden, BinaryTextAndJsonMatchTheGoldenFiles) {
  const GoldenCase& c = GetParam();
  if (std::getenv("FORMPURSUIT_UPDATE_GOLDEN")) GTEST_SKIP() << "golden files are written from the library";
  std::string args = c.cli_args;
  if (const auto pos = args.find("data/"); pos != std::string::npos) args.replace(pos, 0, test::source_path(""));
  const auto text = test::run_cli(args);
  ASSERT_EQ(text.exit_code, 0) << text.err;
  EXPECT_EQ(text.out, slurp(golden_path(std::string(c.name) + ".txt")));
  const auto json = test::run_cli(args + " --json -");
  ASSERT_EQ(json.exit_code, 0) << json.err;
  EXPECT_EQ(json.out, slurp(golden_path(std::string(c.name) + ".json")));
}

TEST_P(Golden, ReportIsTheSameForEveryThreadCount) {
  const GoldenCase& c = GetParam();
  const Scenario scenario = load(c);
  AnalysisOptions one, two;
  one.sample_period = two.sample_period = c.sample_period;
  one.threads = 1;
  two.threads = 2;
  EXPECT_EQ(report_json(scenario, analyze(scenario, one)).dump(), report_json(scenario, analyze(scenario, two)).dump());
}

INSTANTIATE_TEST_SUITE_P(Analyze, Golden, ::testing::ValuesIn(kCases),
                         [](const ::testing::TestParamInfo<GoldenCase>& info) {
                           std::string n = info.param.name;
                           for (char& ch : n)
                             if (!std::isalnum(static_cast<unsigned char>(ch))) ch = '_';
                           return n;
                         });

}  // namespace
}  // namespace formpursuit
