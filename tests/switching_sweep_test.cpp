// `sweep --param period|dwell` (extensions.md section 4, docs/simulation.md): the rescaled
// switching signal (model/switch_variants.hpp) and the sweep's certificate and run columns.

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <cmath>
#include <fstream>
#include <string>

#include "formpursuit/batch/sweep.hpp"
#include "formpursuit/certify/switched.hpp"
#include "formpursuit/core/errors.hpp"
#include "formpursuit/model/switch_variants.hpp"
#include "formpursuit/model/switching.hpp"
#include "formpursuit/run/simulation.hpp"
#include "test_util.hpp"

namespace formpursuit {
namespace {

using nlohmann::json;

std::string fixture_path() { return test::source_path("tests/data/switching/joint.json"); }
json sweep_fixture_json() { return json::parse(test::slurp(fixture_path()), nullptr, true, /*ignore_comments=*/true); }
Scenario sweep_fixture() { return parse_scenario(test::slurp(fixture_path()), "joint.json"); }

/// The fixture with random switching (dwell 0.5 s, seed 3) instead of its schedule.
json random_json() {
  json j = sweep_fixture_json();
  j["switching"].erase("schedule");
  j["switching"].erase("period");
  j["switching"]["random"] = {{"dwell", 0.5}, {"seed", 3}};
  return j;
}

SweepSpec period_spec(std::vector<double> values, bool simulate = false) {
  return test::sweep_at("period", std::move(values), simulate);
}

TEST(SwitchVariants, PeriodRescalesEveryTimeInProportion) {
  const Scenario s = sweep_fixture();
  const Scenario same = with_switch_period(s, 1.0);
  EXPECT_EQ(same.switching->schedule[1].t, s.switching->schedule[1].t);  // ratio 1: bit for bit
  const Scenario slow = with_switch_period(s, 12.0);
  EXPECT_EQ(*slow.switching->period, 12.0);
  EXPECT_EQ(slow.switching->schedule[0].t, 0.0);
  EXPECT_DOUBLE_EQ(slow.switching->schedule[1].t, 7.2);  // 0.6 of the period, as in the file
  const auto intervals = slow.switching->period_intervals();
  ASSERT_EQ(intervals.size(), 2u);
  EXPECT_DOUBLE_EQ(intervals[0].duration, 7.2);
  EXPECT_DOUBLE_EQ(intervals[1].duration, 4.8);
  // The reference (time-averaged) graph does not move with the period.
  const auto a = reference_edges(s), b = reference_edges(slow);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t k = 0; k < a.size(); ++k) EXPECT_NEAR(a[k].weight, b[k].weight, 1e-15);
  EXPECT_THROW((void)with_switch_period(s, 0.0), UsageError);
  EXPECT_THROW((void)with_switch_period(s, -1.0), UsageError);
  EXPECT_THROW((void)with_switch_period(s, INFINITY), UsageError);
  EXPECT_THROW((void)with_switch_dwell(s, 0.5), UsageError);  // no random switching
  const Scenario r = parse_scenario(random_json().dump(), "random.json");
  EXPECT_THROW((void)with_switch_period(r, 2.0), UsageError);  // no periodic schedule
  const Scenario longer = with_switch_dwell(r, 2.0);
  EXPECT_EQ(longer.switching->random->dwell, 2.0);
  EXPECT_EQ(longer.switching->random->seed, 3u);
  EXPECT_THROW((void)with_switch_dwell(r, 0.0), UsageError);
}

TEST(SweepSwitching, PeriodPointsAreTheExactCertificate) {
  const Scenario s = sweep_fixture();
  const SweepEvaluator ev(s, period_spec({1.0, 12.0}));
  EXPECT_TRUE(ev.has_switched());
  EXPECT_NE(ev.header().find(",network_abscissa,stable,rho_eta,rho_theta\n"), std::string::npos) << ev.header();
  const NetworkCertificate ref = certify_network(reference_scenario(s));
  for (std::uint64_t k = 0; k < ev.points(); ++k) {
    const SweepPoint p = ev.evaluate(k);
    const SwitchedCertificate c = certify_switching(with_switch_period(s, p.value), ref.design.riccati, ref.drones);
    ASSERT_TRUE(p.switched);
    EXPECT_EQ(p.switched->rho_eta, c.periodic->rho_eta);  // the same computation: the same bits
    EXPECT_EQ(p.switched->rho_theta, c.periodic->rho_theta);
    EXPECT_EQ(p.stable, c.periodic->converges());
    double network = std::max(c.periodic->rate_eta, c.periodic->rate_theta);
    for (const auto& d : ref.drones) network = std::max(network, d.abscissa);
    EXPECT_EQ(p.network_abscissa, network);
    // The CSV row read back is the point (a resumed row).
    const SweepPoint back = ev.point(ev.numbers(p));
    ASSERT_TRUE(back.switched);
    EXPECT_EQ(back.switched->rho_theta, p.switched->rho_theta);
    EXPECT_EQ(ev.row(back), ev.row(p));
  }
  // The fixture's facts (tests/switching_test.cpp ShortPeriodConvergesLongPeriodDoesNot).
  EXPECT_TRUE(ev.evaluate(0).stable);
  EXPECT_FALSE(ev.evaluate(1).stable);
  EXPECT_GT(ev.evaluate(1).switched->rho_theta, 1.0);
}

TEST(SweepSwitching, SimulatedPointsAreTheRescaledScenariosRun) {
  const Scenario s = sweep_fixture();
  const SweepEvaluator ev(s, period_spec({1.0, 3.0}, true));
  for (std::uint64_t k = 0; k < ev.points(); ++k) {
    const SweepPoint p = ev.evaluate(k);
    const Scenario variant = with_switch_period(s, p.value);
    const SimulationSummary run = simulate(variant, SimulationOptions::from_settings(variant.simulation));
    ASSERT_TRUE(p.simulation);
    EXPECT_EQ(p.simulation->final_error, run.final_error);  // bit for bit: the same run
    EXPECT_EQ(p.simulation->peak_u, run.peak_u);
    EXPECT_EQ(p.simulation->run.converged, run.metrics.converged);
    EXPECT_EQ(p.simulation->run.rms_error, run.metrics.rms_error);
  }
  // Period 1 (the file's): the same run as the file itself.
  const SimulationSummary file = simulate(s, SimulationOptions::from_settings(s.simulation));
  EXPECT_EQ(ev.evaluate(0).simulation->final_error, file.final_error);
}

TEST(SweepSwitching, DwellNeedsRandomSwitchingAndASimulation) {
  const Scenario periodic = sweep_fixture();
  SweepSpec spec;
  spec.param = "dwell";
  spec.values = {0.25, 1.0};
  spec.simulate = true;
  EXPECT_THROW(SweepEvaluator(periodic, spec), UsageError);  // no random switching
  spec.param = "period";
  const Scenario random = parse_scenario(random_json().dump(), "random.json");
  EXPECT_THROW(SweepEvaluator(random, spec), UsageError);  // no periodic schedule
  spec.param = "dwell";
  spec.simulate = false;
  EXPECT_THROW(SweepEvaluator(random, spec), UsageError);  // nothing to report without a run
  spec.simulate = true;
  const SweepEvaluator ev(random, spec);
  EXPECT_FALSE(ev.has_switched());
  // The network column: the reference (mean) graph's abscissa at every point.
  const NetworkModel ref = prepare_network_model(reference_scenario(random));
  std::vector<double> w;
  for (const auto& d : random.drones) w.push_back(d.w);
  const double reference = network_abscissa(ref, w, random.gains.mu_eta, random.gains.mu_theta).network;
  for (std::uint64_t k = 0; k < ev.points(); ++k) {
    const SweepPoint p = ev.evaluate(k);
    EXPECT_EQ(p.network_abscissa, reference);
    const Scenario variant = with_switch_dwell(random, p.value);
    const SimulationSummary run = simulate(variant, SimulationOptions::from_settings(variant.simulation));
    EXPECT_EQ(p.simulation->final_error, run.final_error);
  }
  // Too many switching intervals for one run: refused before any point runs.
  spec.values = {1e-6};
  EXPECT_THROW(SweepEvaluator(random, spec), UsageError);
  // Values must be > 0.
  spec.values = {0.0};
  EXPECT_THROW(SweepEvaluator(random, spec), UsageError);
}

TEST(SweepSwitchingCli, PeriodTableCsvAndRefusals) {
  test::TempFile csv("sweep-period.csv");
  const auto r = test::run_cli("sweep " + fixture_path() + " --param period --values 1,12 --out " + csv.path());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("rho_theta"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("stable at 1 of 2 points"), std::string::npos) << r.out;
  const std::string text = test::slurp(csv.path());
  EXPECT_EQ(text.rfind("value,abscissa_1,abscissa_2,abscissa_3,network_abscissa,stable,rho_eta,rho_theta\n", 0), 0u) << text;
  const auto paper = test::run_cli("sweep --param period --values 1,2");
  EXPECT_EQ(paper.exit_code, 2) << paper.err;
  EXPECT_NE(paper.err.find("no periodic switching schedule"), std::string::npos) << paper.err;
  const auto dwell = test::run_cli("sweep " + fixture_path() + " --param dwell --values 1 --simulate");
  EXPECT_EQ(dwell.exit_code, 2) << dwell.err;
  EXPECT_NE(dwell.err.find("no random switching"), std::string::npos) << dwell.err;
}

}  // namespace
}  // namespace formpursuit
