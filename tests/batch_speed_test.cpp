// The fast batch path (issue 15 item 5): the metrics-only sink's light rows give the very
// summary a full run gives, and the Monte-Carlo metrics now computed by the structured exact
// propagator agree with the CVODE path they replaced to that integrator's accuracy.

#include <gtest/gtest.h>

#include <cmath>

#include "formpursuit/batch/montecarlo.hpp"
#include "formpursuit/model/generate.hpp"
#include "formpursuit/run/simulation.hpp"

namespace formpursuit {
namespace {

void expect_same_summary(const SimulationSummary& a, const SimulationSummary& b) {
  EXPECT_EQ(a.integrator, b.integrator);
  EXPECT_EQ(a.outputs, b.outputs);
  EXPECT_EQ(a.initial_error, b.initial_error);
  EXPECT_EQ(a.final_error, b.final_error);
  EXPECT_EQ(a.peak_error, b.peak_error);
  EXPECT_EQ(a.peak_time, b.peak_time);
  EXPECT_EQ(a.settling_time, b.settling_time);
  EXPECT_EQ(a.peak_u, b.peak_u);
  EXPECT_EQ(a.bias_deviation, b.bias_deviation);
  ASSERT_EQ(a.bias_found.size(), b.bias_found.size());
  for (std::size_t i = 0; i < a.bias_found.size(); ++i) EXPECT_EQ(a.bias_found[i], b.bias_found[i]);
}

// MetricsOnlySink reads no rows, so the run computes only e and u per output (and the full
// outputs of the last state): bit-identical summaries to a run whose sink keeps every row, in
// both coordinate systems and for both integrators.
TEST(BatchSpeed, MetricsOnlyRowsGiveTheSameSummaryAsFullRows) {
  const Scenario scenario = paper_scenario();
  for (Coordinates c : {Coordinates::physical, Coordinates::error})
    for (SimulationMethod m : {SimulationMethod::expm, SimulationMethod::bdf}) {
      SimulationOptions o;
      o.coords = c;
      o.method = m;
      o.t_end = 20.0;
      const PreparedSimulation prepared = prepare_simulation(scenario, o);
      MetricsOnlySink light;
      MemorySink full;
      EXPECT_FALSE(light.wants_rows());
      EXPECT_TRUE(full.wants_rows());
      expect_same_summary(simulate(scenario, prepared, o, light), simulate(scenario, prepared, o, full));
    }
}

// The paper's 144 states are below the measured crossover, so `montecarlo --simulate` runs the
// exact propagator. Against CVODE BDF at the scenario's rtol = atol = 1e-10 (the path before):
// CVODE's relative state error on this loop is 4.4e-9 of max ||x||_inf ~ 700 m (section 8 of
// docs/performance.md), i.e. ~3e-6 m absolute; final_error (~1e-7 m at t = 60 s) and peak_u
// are compared with 1e-5 absolute (m, m/s^2), and the settling time, an output time where
// max|e| last crosses 1 % of its initial 146 m, must be the same grid point.
TEST(BatchSpeed, MonteCarloMetricsAgreeWithTheCvodePathToItsAccuracy) {
  MonteCarloSpec spec;
  spec.seed = 11;
  spec.w = Distribution::parse("uniform:0.2:0.8", "--w-dist");
  spec.mu_theta = Distribution::parse("uniform:15:25", "--mu-theta-dist");
  spec.simulate = true;
  const MonteCarloEvaluator ev(paper_scenario(), spec);
  for (std::uint64_t k = 0; k < 4; ++k) {
    const SampleResult r = ev.evaluate(k);
    ASSERT_TRUE(r.simulation);
    const SampleParameters& p = r.parameters;
    const Scenario variant = with_parameters(ev.model().scenario, p.w, p.mu_eta, p.mu_theta);
    SimulationOptions o = SimulationOptions::from_settings(variant.simulation);
    o.method = SimulationMethod::bdf;
    o.threads = 1;
    const SimulationSummary cvode = simulate(variant, o);
    EXPECT_NEAR(r.simulation->final_error, cvode.final_error, 1e-5) << k;
    EXPECT_NEAR(r.simulation->peak_u, cvode.peak_u, 1e-5) << k;
    EXPECT_EQ(r.simulation->settling_time, cvode.settling_time) << k;
    o.method = SimulationMethod::automatic;
    EXPECT_EQ(simulate(variant, o).integrator, "expm");
  }
}

// `--method expm` runs the structured propagator; --verify's reference is still the dense
// expm(A t) x0, and the two agree to the 1e-12 the issue asks (both exact to rounding).
TEST(BatchSpeed, ExpmRunMatchesTheDenseReferenceWithin1e12) {
  SimulationOptions o;
  o.method = SimulationMethod::expm;
  o.verify = true;
  const SimulationSummary s = simulate(paper_scenario(), o);
  EXPECT_EQ(s.integrator, "expm");
  EXPECT_EQ(s.stats.expm_evaluations, 1);
  ASSERT_TRUE(s.verification);
  EXPECT_LT(s.verification->relative_error, 1e-12);
}

// auto_expm_states = 300: nine generated drones (324 states) are above it and run CVODE.
TEST(BatchSpeed, AutoTakesCvodeAboveTheCrossover) {
  GenerateOptions g;
  g.drones = 9;
  g.seers = 1;
  const Scenario nine = generate_scenario(g);
  SimulationOptions o = SimulationOptions::from_settings(nine.simulation);
  o.t_end = 1.0;
  const SimulationSummary s = simulate(nine, o);
  EXPECT_EQ(s.state_dim, 324);
  EXPECT_EQ(s.integrator, "cvode-bdf");
}

}  // namespace
}  // namespace formpursuit
