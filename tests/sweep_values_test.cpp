// Sweep values given by the caller (SweepSpec::values, `sweep --values`), and the one builder
// of simulate's options (run/simulate_request.hpp) in both faces' spellings (issue 12).

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <limits>
#include <string>

#include "formpursuit/batch/sweep.hpp"
#include "formpursuit/core/errors.hpp"
#include "formpursuit/core/output_file.hpp"
#include "formpursuit/run/simulate_request.hpp"
#include "test_util.hpp"

namespace formpursuit {
namespace {

using test::run_cli;

TEST(SweepValues, GivenValuesAreSweptInTheirOrderAndGridValuesGiveTheGridsRows) {
  SweepSpec grid;
  grid.param = "w_3";
  grid.from = -3.0;
  grid.to = 6.0;
  grid.count = 4;
  const SweepEvaluator g(paper_scenario(), grid);
  SweepSpec given = grid;
  given.count = 0;  // unused with values
  for (std::uint64_t k = 0; k < g.points(); ++k) given.values.push_back(g.value(k));
  const SweepEvaluator v(paper_scenario(), given);
  ASSERT_EQ(v.points(), g.points());
  for (std::uint64_t k = 0; k < g.points(); ++k) EXPECT_EQ(v.row(v.evaluate(k)), g.row(g.evaluate(k)));

  given.values = {2.0, -1.0, 2.0};
  const SweepEvaluator any(paper_scenario(), given);
  ASSERT_EQ(any.points(), 3u);
  EXPECT_EQ(any.value(0), 2.0);
  EXPECT_EQ(any.value(1), -1.0);
  EXPECT_EQ(any.row(any.evaluate(0)), any.row(any.evaluate(2)));
}

TEST(SweepValues, ValuesThatAreNotFiniteAreRefused) {
  SweepSpec s;
  s.param = "mu_eta";
  s.values = {1.0, std::numeric_limits<double>::infinity()};
  try {
    (void)SweepEvaluator(paper_scenario(), s);
    ADD_FAILURE() << "no UsageError";
  } catch (const UsageError& e) {
    EXPECT_NE(std::string(e.what()).find("--values: value 2: expected a finite number"), std::string::npos) << e.what();
  }
  s.param = "T";
  s.values = {0.01, 0.0};  // a period must be positive, as on the grid
  EXPECT_THROW((void)SweepEvaluator(paper_scenario(), s), UsageError);
}

TEST(SweepValuesCli, ValuesOrTheGridButNotBoth) {
  const auto ok = run_cli("sweep --param mu_theta --values=0.4,20,1");
  EXPECT_EQ(ok.exit_code, 0) << ok.err;
  EXPECT_NE(ok.out.find("mu_theta at the given values (3 points)"), std::string::npos) << ok.out;
  EXPECT_NE(ok.out.find("stable at 3 of 3 points"), std::string::npos) << ok.out;
  const auto bad = run_cli("sweep --param mu_theta --values=0.4,x");
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_NE(bad.err.find("--values: value 2: expected a finite number"), std::string::npos) << bad.err;
  EXPECT_EQ(run_cli("sweep --param w --values 1 --from 0").exit_code, 2);
  const auto empty = run_cli("sweep --param w --values ''");
  EXPECT_EQ(empty.exit_code, 2);
  EXPECT_NE(empty.err.find("expected at least one value"), std::string::npos) << empty.err;
  const auto missing = run_cli("sweep --param w --from 0 --to 1");
  EXPECT_EQ(missing.exit_code, 2);
  EXPECT_NE(missing.err.find("--from, --to and --count (or --values) is required"), std::string::npos) << missing.err;
  // The grid's preamble is unchanged.
  EXPECT_NE(run_cli("sweep --param w --from 0 --to 1 --count 2").out.find("w from 0 to 1 (2 points)"), std::string::npos);
}

TEST(SimulateRequest, OneBuilderForBothFacesInTheirSpelling) {
  SimulateRequest r;
  r.t_end = 3.0;
  const SimulationOptions o = simulation_options(paper_scenario(), r);
  EXPECT_EQ(o.t_end, 3.0);
  EXPECT_EQ(o.dt, paper_scenario().simulation.dt);  // not given: the scenario's block
  r.linear_solver = "gmres";
  r.method = "expm";
  try {
    (void)simulation_options(paper_scenario(), r, OptionSpelling::command_line);
    ADD_FAILURE();
  } catch (const UsageError& e) {
    EXPECT_STREQ(e.what(), "--linear-solver gmres is CVODE's; --method expm has no linear solver (use bdf, adams or auto)");
  }
  try {
    (void)simulation_options(paper_scenario(), r, OptionSpelling::python);
    ADD_FAILURE();
  } catch (const UsageError& e) {
    EXPECT_STREQ(e.what(), "linear_solver='gmres' is CVODE's; method='expm' has no linear solver (use bdf, adams or auto)");
  }
  r = SimulateRequest{};
  r.export_system = true;
  r.sample_period = 0.01;
  try {
    (void)simulation_options(paper_scenario(), r, OptionSpelling::command_line);
    ADD_FAILURE();
  } catch (const UsageError& e) {
    EXPECT_STREQ(e.what(), "--export-system exports the continuous loop x' = A x; it does not combine with --sample-period");
  }
  r = SimulateRequest{};
  r.coords = "polar";
  try {
    (void)simulation_options(paper_scenario(), r, OptionSpelling::python);
    ADD_FAILURE();
  } catch (const UsageError& e) {
    EXPECT_EQ(std::string(e.what()).rfind("coords: expected one of ", 0), 0u) << e.what();
  }
}

TEST(ScratchFile, IsUnlinkedAndReadsBackWhatWasAppended) {
  const std::string dir = "/tmp/formpursuit-scratch-test-" + std::to_string(::getpid());
  std::filesystem::create_directories(dir);
  ::setenv("TMPDIR", dir.c_str(), 1);
  {
    ScratchFile f;
    EXPECT_EQ(f.directory(), dir);
    const double v[3] = {1.5, -0.0, 7.0};
    f.append(v, sizeof v);
    EXPECT_EQ(f.size(), sizeof v);
    double back[3] = {0, 0, 0};
    EXPECT_EQ(f.read(0, back, sizeof back), sizeof back);
    EXPECT_EQ(back[2], 7.0);
    EXPECT_TRUE(std::signbit(back[1]));
    EXPECT_EQ(f.read(sizeof v, back, 8), 0u);  // the end
    EXPECT_TRUE(std::filesystem::is_empty(dir));  // no name in the directory
  }
  ::setenv("TMPDIR", (dir + "/missing").c_str(), 1);
  try {
    ScratchFile f;
    ADD_FAILURE();
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()).rfind("cannot create a temporary file in " + dir + "/missing: ", 0), 0u) << e.what();
  }
  ::unsetenv("TMPDIR");
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace formpursuit
