// sweep --simulate and montecarlo --simulate of a base design that is not certified: refused
// with exit 4 and the certificate's message, like simulate, unless --force (issue 10). Before,
// every point silently got nan metrics.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>

#include "formpursuit/batch/montecarlo.hpp"
#include "formpursuit/batch/sweep.hpp"
#include "formpursuit/core/errors.hpp"
#include "test_util.hpp"

namespace formpursuit {
namespace {

using test::expect_one_error_line;
using test::run_cli;

const std::string kUncertified = test::uncertified_scenario_path();

TEST(BatchForce, LibraryRefusesAnUncertifiedBaseDesignUnlessForced) {
  const Scenario s = load_scenario(kUncertified);
  MonteCarloSpec mc;
  mc.simulate = true;
  try {
    const MonteCarloEvaluator ev(s, mc);
    ADD_FAILURE() << "no DesignError";
  } catch (const DesignError& e) {
    const std::string what = e.what();
    EXPECT_EQ(what.rfind("the nominal design is not certified: ", 0), 0u) << what;
    EXPECT_NE(what.find("(montecarlo --simulate refuses to simulate it; --force simulates it anyway)"), std::string::npos)
        << what;
  }
  mc.force = true;
  const MonteCarloEvaluator forced(s, mc);
  const SampleResult r = forced.evaluate(0);
  ASSERT_TRUE(r.simulation.has_value());
  EXPECT_TRUE(std::isfinite(r.simulation->final_error));  // simulated, not the old nan
  EXPECT_TRUE(std::isfinite(r.simulation->peak_u));

  SweepSpec sw;
  sw.param = "w";
  sw.from = 0.0;
  sw.to = 0.5;
  sw.count = 2;
  sw.simulate = true;
  EXPECT_THROW((void)SweepEvaluator(s, sw), DesignError);
  sw.force = true;
  const SweepEvaluator sweep(s, sw);
  const SweepPoint p = sweep.evaluate(0);
  ASSERT_TRUE(p.simulation.has_value());
  EXPECT_TRUE(std::isfinite(p.simulation->final_error));

  // Without --simulate nothing is simulated and nothing is refused; --force alone is a usage error.
  sw.simulate = false;
  sw.force = false;
  EXPECT_NO_THROW((void)SweepEvaluator(s, sw));
  sw.force = true;
  EXPECT_THROW((void)SweepEvaluator(s, sw), UsageError);
  mc.simulate = false;
  EXPECT_THROW((void)MonteCarloEvaluator(s, mc), UsageError);
}

TEST(BatchForce, ACertifiedBaseDesignKeepsItsBytes) {
  // The paper design is certified: --simulate runs as before, and --force changes nothing
  // where every point is certified.
  const auto plain = run_cli("sweep --param w_3 --from 0 --to 1 --count 2 --simulate");
  const auto forced = run_cli("sweep --param w_3 --from 0 --to 1 --count 2 --simulate --force");
  EXPECT_EQ(plain.exit_code, 0) << plain.err;
  EXPECT_EQ(plain.out, forced.out);
}

TEST(BatchForceCli, SweepSimulateRefusesAnUncertifiedDesignUnlessForced) {
  const std::string args = "sweep " + kUncertified + " --param w --from 0 --to 1 --count 2 --simulate";
  const auto refused = run_cli(args);
  expect_one_error_line(refused, 4, "error: design infeasible: the nominal design is not certified: ");
  EXPECT_NE(refused.err.find("(sweep --simulate refuses to simulate it; --force simulates it anyway)"), std::string::npos);
  EXPECT_TRUE(refused.out.empty()) << refused.out;
  const auto forced = run_cli(args + " --force");
  EXPECT_EQ(forced.exit_code, 0) << forced.err;
  EXPECT_EQ(forced.out.find("nan"), std::string::npos) << forced.out;
  // The sweep without --simulate is not refused (the abscissae are the finding).
  EXPECT_EQ(run_cli("sweep " + kUncertified + " --param w --from 0 --to 1 --count 2").exit_code, 0);
  expect_one_error_line(run_cli("sweep --param w --from 0 --to 1 --count 2 --force"), 2,
                        "--force applies only with --simulate");
}

TEST(BatchForceCli, MontecarloSimulateRefusesAnUncertifiedDesignUnlessForced) {
  const std::string args = "montecarlo " + kUncertified + " --samples 2 --simulate --threads 1";
  const auto refused = run_cli(args);
  expect_one_error_line(refused, 4, "error: design infeasible: the nominal design is not certified: ");
  EXPECT_NE(refused.err.find("(montecarlo --simulate refuses to simulate it; --force simulates it anyway)"),
            std::string::npos);
  test::TempFile csv("batch-force-mc.csv");
  const auto forced = run_cli(args + " --force --out " + csv.path());
  EXPECT_EQ(forced.exit_code, 0) << forced.err;
  const std::string rows = test::slurp(csv.path());
  EXPECT_NE(rows.find("final_error"), std::string::npos) << rows;
  EXPECT_EQ(rows.find("nan"), std::string::npos) << rows;
  EXPECT_EQ(run_cli("montecarlo " + kUncertified + " --samples 2 --threads 1").exit_code, 0);
  expect_one_error_line(run_cli("montecarlo --samples 2 --force"), 2, "--force applies only with --simulate");
}

}  // namespace
}  // namespace formpursuit
