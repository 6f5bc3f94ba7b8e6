// The batch side of actuator limits and switching seeds (issues 14 and 13; extensions.md
// section 4): `sweep --param u_max`, `montecarlo --u-max-dist`, and `montecarlo --vary-seeds`
// on random switching. Every simulated point or sample must equal a direct simulate of the
// same settings bit for bit (the faces' one options builder, run/simulate_request.hpp).

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string>

#include "formpursuit/batch/montecarlo.hpp"
#include "formpursuit/batch/sweep.hpp"
#include "formpursuit/certify/certification.hpp"
#include "formpursuit/core/errors.hpp"
#include "formpursuit/core/rng.hpp"
#include "formpursuit/model/input_limit.hpp"
#include "formpursuit/model/switch_seed.hpp"
#include "formpursuit/model/switching.hpp"
#include "formpursuit/run/simulate_request.hpp"
#include "formpursuit/run/simulation.hpp"
#include "test_util.hpp"

namespace formpursuit {
namespace {

using nlohmann::json;
constexpr double kUmaxInf = std::numeric_limits<double>::infinity();

/// The paper scenario over 3 s: long enough for u_max = 50 m/s^2 to saturate (the run asks
/// for about 1472 m/s^2 at the start), short enough for a test.
Scenario umax_paper() {
  Scenario s = paper_scenario();
  s.simulation.t_end = 3.0;
  return s;
}

/// What `simulate --u-max V` reports (the CLI's options builder): the reference of a batch row.
SimulationSummary umax_direct(const Scenario& s, std::optional<double> u_max) {
  SimulateRequest r;
  r.u_max = u_max;
  return simulate(s, simulation_options(s, r));
}

/// Every metric of a batch row equals the direct run's, bit for bit.
void expect_umax_same_run(const SimulationMetrics& m, const SimulationSummary& s) {
  EXPECT_FALSE(m.rejected);
  EXPECT_EQ(m.final_error, s.final_error);
  EXPECT_EQ(m.settling_time, s.settling_time);
  EXPECT_EQ(m.peak_u, s.peak_u);
  EXPECT_EQ(m.run.converged, s.metrics.converged);
  EXPECT_EQ(m.run.rms_error, s.metrics.rms_error);
  EXPECT_EQ(m.run.saturated_fraction, s.metrics.saturated_fraction);
}

SweepSpec umax_spec(std::vector<double> values, bool simulate = true) { return test::sweep_at("u_max", std::move(values), simulate); }

TEST(UmaxSweep, EachPointIsTheDirectRunWithThatLimit) {
  const Scenario s = umax_paper();
  const SweepEvaluator ev(s, umax_spec({50.0, kUmaxInf}));
  const SweepPoint limited = ev.evaluate(0), free_run = ev.evaluate(1);
  ASSERT_TRUE(limited.simulation && free_run.simulation);
  expect_umax_same_run(*limited.simulation, umax_direct(s, 50.0));
  EXPECT_GT(limited.simulation->run.saturated_fraction, 0.0);
  // inf switches the limit off: the unlimited run, bit for bit.
  expect_umax_same_run(*free_run.simulation, umax_direct(s, std::nullopt));
  EXPECT_EQ(free_run.simulation->run.saturated_fraction, 0.0);
  // The certificate columns are the base scenario's linear certificate at every point.
  const NetworkCertificate cert = certify_network(s);
  for (const SweepPoint* p : {&limited, &free_run}) {
    EXPECT_EQ(p->network_abscissa, ev.evaluate(0).network_abscissa);
    EXPECT_EQ(p->stable, cert.network_abscissa < 0.0);
    ASSERT_EQ(p->drone_abscissa.size(), s.drones.size());
    for (std::size_t i = 0; i < s.drones.size(); ++i)  // two routes to the same eigenvalues: 1e-9 relative
      EXPECT_NEAR(p->drone_abscissa[i], cert.drones[i].abscissa, 1e-9 * std::abs(cert.drones[i].abscissa));
  }
  std::string header = "value";
  for (const Drone& d : s.drones) header += ",abscissa_" + std::to_string(d.id);
  EXPECT_EQ(ev.header(), header + ",network_abscissa,stable,final_error,settling_time,peak_u,converged,rms_error,"
                                  "saturated_fraction\n");
  // A row (inf included) decodes to the same numbers: --resume.
  for (const SweepPoint* p : {&limited, &free_run}) {
    const std::vector<double> v = ev.numbers(*p);
    EXPECT_EQ(ev.numbers(ev.point(v)), v);
  }
  EXPECT_NE(ev.row(free_run).find("inf,"), std::string::npos) << ev.row(free_run);
}

TEST(UmaxSweep, DroneLimitsAndAntiWindupOfTheFile) {
  // A drone's own u_max is replaced by the point's (as --u-max does); the file's anti-windup applies.
  Scenario s = umax_paper();
  s.drones[2].u_max = 5.0;
  s.limits.anti_windup = AntiWindup::observer;
  const SweepEvaluator ev(s, umax_spec({50.0}));
  const SweepPoint p = ev.evaluate(0);
  expect_umax_same_run(*p.simulation, umax_direct(s, 50.0));
  // with_u_max is that override: the same run as the scenario with every limit at 50.
  expect_umax_same_run(*p.simulation, umax_direct(with_u_max(s, 50.0), std::nullopt));
  Scenario plain = s;
  plain.limits.anti_windup = AntiWindup::none;
  EXPECT_NE(p.simulation->final_error, umax_direct(plain, 50.0).final_error);  // the scheme acted
}

TEST(UmaxSweep, Refusals) {
  const Scenario s = umax_paper();
  EXPECT_THROW(SweepEvaluator(s, umax_spec({50.0}, false)), UsageError);  // needs --simulate
  EXPECT_THROW(SweepEvaluator(s, umax_spec({0.0})), UsageError);          // > 0
  EXPECT_THROW(SweepEvaluator(s, umax_spec({-3.0})), UsageError);
  EXPECT_THROW(SweepEvaluator(s, umax_spec({std::nan("")})), UsageError);
  SweepSpec grid = umax_spec({});
  grid.from = 0.0;  // the grid's first value is no limit
  grid.to = 10.0;
  grid.count = 3;
  EXPECT_THROW(SweepEvaluator(s, grid), UsageError);
  grid.from = 10.0;
  const SweepEvaluator ok(s, grid);
  EXPECT_EQ(ok.value(1), 10.0);
  // Another parameter still refuses inf in --values.
  SweepSpec w;
  w.param = "w";
  w.values = {kUmaxInf};
  EXPECT_THROW(SweepEvaluator(s, w), UsageError);
  // A switching scenario: the saturated loop runs on one fixed graph.
  const Scenario joint = load_scenario(test::source_path("tests/data/switching/joint.json"));
  EXPECT_THROW(SweepEvaluator(joint, umax_spec({50.0})), UsageError);
}

TEST(UmaxSweepCli, ValuesTakeInfAndTheRefusalsExit2) {
  const test::TempFile out("umax-sweep.csv");
  const auto bad = test::run_cli("sweep --param u_max --values 50,inf");
  test::expect_one_error_line(bad, 2, "add --simulate");
  test::expect_one_error_line(test::run_cli("sweep --param u_max --values 0 --simulate"), 2, "--values: value 1");
  test::expect_one_error_line(test::run_cli("sweep --param w --values inf"), 2, "--values: value 1");
  // The CLI reads inf (the --u-max spelling) and writes it in the value column.
  json j = json::parse(embedded_paper_scenario(), nullptr, true, true);
  j["simulation"]["t_end"] = 0.5;
  const test::TempFile file("umax-sweep.json");
  std::ofstream(file.path()) << j.dump();
  const auto r = test::run_cli("sweep " + file.path() + " --param u_max --values 50,inf --simulate --out " + out.path());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string csv = test::slurp(out.path());
  EXPECT_NE(csv.find("\ninf,"), std::string::npos) << csv;
  // --resume of a complete file with an inf row: nothing to add, the same bytes.
  const auto again = test::run_cli("sweep " + file.path() + " --param u_max --values 50,inf --simulate --resume --out " + out.path());
  EXPECT_EQ(again.exit_code, 0) << again.err;
  EXPECT_EQ(test::slurp(out.path()), csv);
}

TEST(UmaxSweepCli, AntiWindupOverridesTheFilesSchemeForTheRuns) {
  const Scenario s = umax_paper();
  EXPECT_EQ(with_anti_windup(s, "observer", true, "--anti-windup").limits.anti_windup, AntiWindup::observer);
  EXPECT_THROW((void)with_anti_windup(s, "bogus", true, "--anti-windup"), UsageError);
  EXPECT_THROW((void)with_anti_windup(s, "observer", false, "--anti-windup"), UsageError);  // needs --simulate
  json j = json::parse(embedded_paper_scenario(), nullptr, true, true);
  j["simulation"]["t_end"] = 0.5;
  const test::TempFile file("umax-aw.json"), out("umax-aw.csv");
  std::ofstream(file.path()) << j.dump();
  const std::string args = "sweep " + file.path() + " --param u_max --values 50 --simulate --anti-windup observer";
  ASSERT_EQ(test::run_cli(args + " --out " + out.path()).exit_code, 0);
  // The row is the library's point of the scenario with the observer scheme, byte for byte.
  Scenario observer = parse_scenario(j.dump(), "umax-aw.json");
  observer.limits.anti_windup = AntiWindup::observer;
  const SweepEvaluator ev(observer, umax_spec({50.0}));
  EXPECT_EQ(test::slurp(out.path()), ev.header() + ev.row(ev.evaluate(0)));
  Scenario none = observer;
  none.limits.anti_windup = AntiWindup::none;
  const SweepEvaluator plain(none, umax_spec({50.0}));
  EXPECT_NE(plain.row(plain.evaluate(0)), ev.row(ev.evaluate(0)));
  test::expect_one_error_line(test::run_cli("sweep --param u_max --values 50 --anti-windup observer"), 2, "--anti-windup");
  test::expect_one_error_line(test::run_cli("montecarlo --samples 2 --anti-windup observer"), 2, "--anti-windup");
  test::expect_one_error_line(test::run_cli("montecarlo --samples 2 --simulate --anti-windup bogus"), 2, "--anti-windup");
}

MonteCarloSpec umax_mc(const std::string& dist, bool simulate = true) {
  MonteCarloSpec spec;
  spec.seed = 5;
  spec.simulate = simulate;
  spec.u_max = Distribution::parse(dist, "--u-max-dist");
  return spec;
}

TEST(UmaxMonteCarlo, SampleKIsTheDirectRunWithItsLimit) {
  const Scenario s = umax_paper();
  const MonteCarloEvaluator ev(s, umax_mc("uniform:20:200"));
  const std::size_t N = s.drones.size();
  for (std::uint64_t k : {0u, 3u}) {
    const SampleResult r = ev.evaluate(k);
    ASSERT_TRUE(r.parameters.u_max && r.simulation);
    // The documented stream: 6 + N, counters 0 and 1 (uniform: the first).
    EXPECT_EQ(*r.parameters.u_max, 20.0 + 180.0 * counter_uniform(5, k, u_max_stream(N), 0));
    expect_umax_same_run(*r.simulation, umax_direct(s, *r.parameters.u_max));
    EXPECT_GT(r.simulation->run.saturated_fraction, 0.0);
  }
  const std::string header = ev.header();
  EXPECT_NE(header.find(",rms_error,saturated_fraction,u_max\n"), std::string::npos) << header;
  EXPECT_EQ(std::count(header.begin(), header.end(), ','), static_cast<long>(ev.columns() - 1));
  // The abscissae do not depend on the limit: those without --u-max-dist.
  MonteCarloSpec plain = umax_mc("");
  EXPECT_EQ(MonteCarloEvaluator(s, plain).evaluate(3).abscissa.network, ev.evaluate(3).abscissa.network);
  // fixed:V is every sample's V.
  EXPECT_EQ(*MonteCarloEvaluator(s, umax_mc("fixed:50")).parameters(9).u_max, 50.0);
}

TEST(UmaxMonteCarlo, Refusals) {
  const Scenario s = umax_paper();
  EXPECT_THROW(MonteCarloEvaluator(s, umax_mc("fixed:50", false)), UsageError);  // needs --simulate
  EXPECT_THROW(MonteCarloEvaluator(s, umax_mc("fixed:0")), UsageError);
  EXPECT_THROW(MonteCarloEvaluator(s, umax_mc("fixed:-2")), UsageError);
  EXPECT_THROW(MonteCarloEvaluator(s, umax_mc("uniform:0:10")), UsageError);
  EXPECT_THROW(MonteCarloEvaluator(s, umax_mc("normal:50:5")), UsageError);
  const Scenario joint = load_scenario(test::source_path("tests/data/switching/joint.json"));
  EXPECT_THROW(MonteCarloEvaluator(joint, umax_mc("fixed:50")), UsageError);
  test::expect_one_error_line(test::run_cli("montecarlo --samples 2 --u-max-dist fixed:50"), 2, "add --simulate");
  test::expect_one_error_line(test::run_cli("montecarlo --samples 2 --u-max-dist fixed:inf --simulate"), 2, "--u-max-dist");
}

TEST(UmaxMonteCarloCli, ResumeCompletesAFileWithTheUmaxColumn) {
  json j = json::parse(embedded_paper_scenario(), nullptr, true, true);
  j["simulation"]["t_end"] = 0.5;
  const test::TempFile file("umax-mc.json"), full("umax-mc-full.csv");
  std::ofstream(file.path()) << j.dump();
  const std::string args = "montecarlo " + file.path() + " --samples 3 --simulate --u-max-dist uniform:20:200 --threads 2";
  ASSERT_EQ(test::run_cli(args + " --out " + full.path()).exit_code, 0);
  const std::string bytes = test::slurp(full.path());
  EXPECT_NE(bytes.find(",saturated_fraction,u_max\n"), std::string::npos) << bytes;
  // The header and the first row only, then --resume: the same bytes as the uninterrupted run.
  const std::size_t second_row = bytes.find('\n', bytes.find('\n') + 1) + 1;
  std::filesystem::resize_file(full.path(), second_row);  // the digest file beside it stays
  const auto resumed = test::run_cli(args + " --resume --out " + full.path());
  ASSERT_EQ(resumed.exit_code, 0) << resumed.err;
  EXPECT_EQ(test::slurp(full.path()), bytes);
  // Without --u-max-dist the header differs: the file is not resumed.
  const auto other = test::run_cli("montecarlo " + file.path() + " --samples 3 --simulate --threads 2 --resume --out " + full.path());
  EXPECT_EQ(other.exit_code, 2) << other.err;
}

/// tests/data/switching/joint.json with random switching (dwell 0.5 s, seed 3) and a 4 s run.
Scenario umax_random_switching() {
  json j = json::parse(test::slurp(test::source_path("tests/data/switching/joint.json")), nullptr, true, true);
  j["switching"].erase("schedule");
  j["switching"].erase("period");
  j["switching"]["random"] = {{"dwell", 0.5}, {"seed", 3}};
  j["simulation"]["t_end"] = 4.0;
  return parse_scenario(j.dump(), "random.json");
}

TEST(SwitchSeedMonteCarlo, VarySeedsDerivesSampleKsSwitchingSeed) {
  const Scenario s = umax_random_switching();
  MonteCarloSpec spec;
  spec.seed = 17;
  spec.simulate = true;
  spec.vary_seeds = true;
  spec.w = Distribution::parse("uniform:0:0.5", "--w-dist");
  const MonteCarloEvaluator ev(s, spec);
  const std::size_t N = s.drones.size();
  std::vector<double> finals;
  for (std::uint64_t k : {0u, 1u, 4u}) {
    const SampleResult r = ev.evaluate(k);
    ASSERT_TRUE(r.parameters.switch_seed && r.simulation);
    EXPECT_EQ(*r.parameters.switch_seed, counter_bits(17, k, switch_seed_stream(N), 0));
    // simulate --switch-seed S_k of the scenario with the sample's w.
    const Scenario one = with_switch_seed(with_parameters(s, r.parameters.w, s.gains.mu_eta, s.gains.mu_theta),
                                          *r.parameters.switch_seed);
    const SimulationSummary direct = umax_direct(one, std::nullopt);
    expect_umax_same_run(*r.simulation, direct);
    EXPECT_GT(direct.switches, 0u);
    finals.push_back(r.simulation->final_error);
  }
  EXPECT_NE(finals[0], finals[1]);
  const std::string header = ev.header();
  EXPECT_NE(header.find(",saturated_fraction,link_seed,noise_seed,switch_seed\n"), std::string::npos) << header;
  EXPECT_EQ(std::count(header.begin(), header.end(), ','), static_cast<long>(ev.columns() - 1));
  // The switching seed column holds the whole number.
  const std::string row = ev.row(ev.evaluate(1));
  EXPECT_EQ(row.substr(row.rfind(',') + 1), std::to_string(counter_bits(17, 1, switch_seed_stream(N), 0)) + "\n");
  // Without --vary-seeds: the file's seed, the same run at every sample with the same parameters.
  spec.vary_seeds = false;
  spec.w = Distribution{};
  const MonteCarloEvaluator fixed(s, spec);
  EXPECT_EQ(fixed.header().find("switch_seed"), std::string::npos);
  expect_umax_same_run(*fixed.evaluate(2).simulation, umax_direct(s, std::nullopt));
}

TEST(SwitchSeedMonteCarlo, ASwitchingScenarioIsDesignedOnItsReferenceGraph) {
  // The periodic fixture has no top-level edges: montecarlo designs on the reference graph (the
  // time average), as simulate does, and each sample runs the switched loop.
  const Scenario s = load_scenario(test::source_path("tests/data/switching/joint.json"));
  MonteCarloSpec spec;
  const NetworkCertificate reference = certify_network(reference_scenario(s));
  const SampleResult r = MonteCarloEvaluator(s, spec).evaluate(0);
  EXPECT_EQ(r.abscissa.network, MonteCarloEvaluator(reference_scenario(s), spec).evaluate(0).abscissa.network);
  // Two routes to the same eigenvalues (the certificate's, the model's evaluators): 1e-9 relative.
  EXPECT_NEAR(r.abscissa.network, reference.network_abscissa, 1e-9 * std::abs(reference.network_abscissa));
  Scenario shorter = s;
  shorter.simulation.t_end = 4.0;
  spec.simulate = true;
  const SampleResult run = MonteCarloEvaluator(shorter, spec).evaluate(0);
  const SimulationSummary direct = umax_direct(shorter, std::nullopt);
  EXPECT_GT(direct.switches, 0u);
  expect_umax_same_run(*run.simulation, direct);
  // --vary-seeds on a periodic schedule without links or noise: no seed to vary.
  spec.vary_seeds = true;
  EXPECT_THROW(MonteCarloEvaluator(shorter, spec), UsageError);
}

TEST(SwitchingSweep, AParameterPointRunsTheSwitchedLoopOnTheReferenceDesign) {
  // sweep --param w_1 --simulate on the periodic fixture (no top-level edges): the point's run is
  // the switched loop of the scenario with w_1 = v (simulate of that scenario), designed on the
  // reference graph; before, the sweep designed on the top-level `edges` and ran a static loop.
  Scenario s = load_scenario(test::source_path("tests/data/switching/joint.json"));
  s.simulation.t_end = 4.0;
  const SweepEvaluator ev(s, test::sweep_at("w_1", {0.1}, true));
  const SweepPoint p = ev.evaluate(0);
  ASSERT_TRUE(p.simulation);
  std::vector<double> w;
  for (const auto& d : s.drones) w.push_back(d.w);
  w[0] = 0.1;
  const SimulationSummary direct = umax_direct(with_parameters(s, w, s.gains.mu_eta, s.gains.mu_theta), std::nullopt);
  EXPECT_GT(direct.switches, 0u);
  expect_umax_same_run(*p.simulation, direct);
  // The sampled-law radii are one fixed graph's: refused on a switching scenario (exit 2).
  for (const char* param : {"T", "loss", "delay", "sigma_p"}) {
    EXPECT_THROW(SweepEvaluator(s, test::sweep_at(param, {0.01}, false)), UsageError) << param;
  }
}

}  // namespace
}  // namespace formpursuit
