// Switching topologies (model.md section 10): the scenario block and its validation, the
// signal sigma(t), the switched certificate and switched runs.

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <unsupported/Eigen/MatrixFunctions>

#include <cmath>
#include <cstdint>
#include <fstream>
#include <sstream>
#include <string>

#include "formpursuit/certify/switched.hpp"
#include "formpursuit/core/errors.hpp"
#include "formpursuit/loop/sampled_data.hpp"
#include "formpursuit/loop/switched_loop.hpp"
#include "formpursuit/loop/switched_sampled.hpp"
#include "formpursuit/model/switching.hpp"
#include "formpursuit/run/simulation.hpp"
#include "test_util.hpp"

namespace formpursuit {
namespace {

using nlohmann::json;

std::string fixture_text() { return test::slurp(test::source_path("tests/data/switching/joint.json")); }

json fixture_json() { return json::parse(fixture_text(), nullptr, true, /*ignore_comments=*/true); }

Scenario fixture() { return parse_scenario(fixture_text(), "joint.json"); }

/// The fixture with its schedule scaled to period P (the switch at 0.6 P).
Scenario fixture_with_period(double P) {
  json j = fixture_json();
  j["switching"]["schedule"][1]["t"] = 0.6 * P;
  j["switching"]["period"] = P;
  return parse_scenario(j.dump(), "joint.json");
}

/// parse_scenario of `j` must fail at `path` with a message containing `words`.
void expect_error(const json& j, const std::string& path, const std::string& words) {
  try {
    (void)parse_scenario(j.dump(), "edited.json");
    ADD_FAILURE() << "no error; expected one at " << path;
  } catch (const ScenarioError& e) {
    EXPECT_EQ(e.path(), path) << e.what();
    EXPECT_NE(std::string(e.what()).find(words), std::string::npos) << e.what();
  }
}

TEST(Switching, ParsesTheFixture) {
  const Scenario s = fixture();
  ASSERT_TRUE(s.switching);
  EXPECT_TRUE(s.edges.empty());
  EXPECT_FALSE(s.switching->static_graph);
  ASSERT_EQ(s.switching->graphs.size(), 2u);
  EXPECT_EQ(s.switching->graphs[1].name, "b");
  ASSERT_EQ(s.switching->schedule.size(), 2u);
  EXPECT_EQ(s.switching->schedule[1].graph, 1u);
  EXPECT_EQ(*s.switching->period, 1.0);
  EXPECT_EQ(s.switching->graph_at(0.59), 0u);
  EXPECT_EQ(s.switching->graph_at(0.6), 1u);   // right-continuous
  EXPECT_EQ(s.switching->graph_at(1.0), 0u);   // periodic
  EXPECT_EQ(s.switching->graph_at(7.7), 1u);
  const auto segments = s.switching->segments(2.0);
  ASSERT_EQ(segments.size(), 5u);  // [0, .6) [.6, 1) [1, 1.6) [1.6, 2) [2, 2.6)
  EXPECT_EQ(segments[3].start, 1.6);
  EXPECT_EQ(segments[4].start, 2.0);
  const auto iv = s.switching->period_intervals();
  ASSERT_EQ(iv.size(), 2u);
  EXPECT_DOUBLE_EQ(iv[0].duration, 0.6);
  EXPECT_DOUBLE_EQ(iv[1].duration, 0.4);
}

TEST(Switching, AFileWithoutTheBlockIsUnchanged) {
  const Scenario paper = paper_scenario();
  EXPECT_FALSE(paper.switching);
  EXPECT_EQ(paper.edges.size(), 4u);
}

TEST(Switching, ValidationErrorsNameTheirPath) {
  json j = fixture_json();
  j["switching"]["schedule"][1]["graph"] = "c";
  expect_error(j, "switching.schedule[1].graph", "unknown graph name \"c\"");

  j = fixture_json();
  j["switching"]["schedule"][1]["t"] = 0;
  expect_error(j, "switching.schedule[1].t", "strictly increasing");

  j = fixture_json();
  j["switching"]["schedule"][0]["t"] = 0.1;
  expect_error(j, "switching.schedule[0].t", "first entry's t to be 0");

  j = fixture_json();
  j["switching"]["graphs"][1]["edges"][0]["from"] = 9;
  expect_error(j, "switching.graphs[1].edges[0].from", "no drone has id 9");

  j = fixture_json();
  j["switching"]["period"] = 0.6;
  expect_error(j, "switching.period", "beyond the last t");

  j = fixture_json();
  j["switching"]["random"] = {{"dwell", 0.5}, {"seed", 1}};
  expect_error(j, "switching.random", "not both");

  j = fixture_json();
  j["switching"]["graphs"][1]["name"] = "a";
  expect_error(j, "switching.graphs[1].name", "duplicate graph name");

  j = fixture_json();
  j["switching"]["shedule"] = j["switching"]["schedule"];
  expect_error(j, "switching.shedule", "did you mean \"schedule\"");

  j = fixture_json();
  j["switching"].erase("schedule");
  j["switching"].erase("period");
  expect_error(j, "switching", "expected \"schedule\"");

  j = fixture_json();
  j["switching"].erase("schedule");
  j["switching"].erase("period");
  j["switching"]["random"] = {{"dwell", 0}, {"seed", 1}};
  expect_error(j, "switching.random.dwell", "dwell time > 0");

  j = fixture_json();
  j["edges"] = json::array({{{"from", 1}, {"to", 2}, {"weight", 1}}});
  expect_error(j, "edges", "equal one of switching.graphs");

  j = fixture_json();
  j.erase("switching");
  expect_error(j, "edges", "required field missing");
}

TEST(Switching, StaticEdgesEqualToAGraphAreAccepted) {
  json j = fixture_json();
  // Graph b in another order: equality is as a set of edges.
  j["edges"] = json::array({{{"from", 3}, {"to", 1}, {"weight", 0.5}}, {{"from", 1}, {"to", 3}, {"weight", 0.2}}});
  const Scenario s = parse_scenario(j.dump());
  ASSERT_TRUE(s.switching->static_graph);
  EXPECT_EQ(*s.switching->static_graph, 1u);
  EXPECT_NO_THROW(require_static_graph(s, "robust"));
  try {
    require_static_graph(fixture(), "robust");
    ADD_FAILURE() << "no error";
  } catch (const ScenarioError& e) {
    EXPECT_EQ(e.path(), "edges");
  }
}

// model.md section 10, written out independently of core/rng.
std::uint64_t H(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

TEST(Switching, RandomSignalFollowsTheFormula) {
  Switching sw;
  sw.graphs = {{"a", {}}, {"b", {}}, {"c", {}}};
  sw.random = RandomDwell{0.5, 7};
  std::size_t changes = 0;
  for (std::uint64_t k = 0; k < 200; ++k) {
    const std::uint64_t bits = H(H(H(7) ^ k) ^ (0 * 0xd1b54a32d192ed03ULL + 0));
    const double u = (static_cast<double>(bits >> 11) + 0.5) * 0x1.0p-53;
    const auto g = static_cast<std::size_t>(std::floor(u * 3));
    EXPECT_EQ(sw.graph_at(0.5 * static_cast<double>(k) + 0.25), g) << "k = " << k;
    EXPECT_EQ(random_graph_index(7, k, 3), g);
    if (k > 0 && g != random_graph_index(7, k - 1, 3)) ++changes;
  }
  // Merged segments: one per change of graph, plus the first.
  EXPECT_EQ(sw.segments(0.5 * 199).size(), changes + 1);
  EXPECT_GT(changes, 100u);  // about 2/3 of 199 for three graphs
}

SimulationOptions options_for(const Scenario& s) {
  SimulationOptions o = SimulationOptions::from_settings(s.simulation);
  o.threads = 1;
  return o;
}

/// The static scenario and the same with a one-entry schedule on its graph (edges omitted).
std::pair<Scenario, Scenario> static_and_single_schedule(const std::string& name) {
  json j = json::parse(test::slurp(test::source_path("data/scenarios/" + name)), nullptr, true, true);
  const Scenario fixed = parse_scenario(j.dump(), name);
  j["switching"] = {{"graphs", json::array({{{"name", "only"}, {"edges", j["edges"]}}})},
                    {"schedule", json::array({{{"t", 0}, {"graph", "only"}}})}};
  j.erase("edges");
  return {fixed, parse_scenario(j.dump(), name)};
}

void expect_same_csv(const Scenario& fixed, const Scenario& switched, SimulationOptions o, const std::string& tag) {
  test::TempFile a("switching-static-" + tag + ".csv"), b("switching-single-" + tag + ".csv");
  o.csv_path = a.path();
  const SimulationSummary sa = simulate(fixed, o);
  o.csv_path = b.path();
  const SimulationSummary sb = simulate(switched, o);
  EXPECT_EQ(sb.integrator, "switched-" + sa.integrator);
  const std::string ca = test::slurp(a.path()), cb = test::slurp(b.path());
  ASSERT_GT(ca.size(), 1000u);
  EXPECT_TRUE(ca == cb) << tag << ": the CSV files differ";
}

TEST(Switching, SingleGraphScheduleEqualsTheStaticRunBitForBit) {
  // swarm-6 has 6 drones (CVODE BDF under auto); the paper scenario runs by expm when asked.
  auto [fixed, single] = static_and_single_schedule("swarm-6.json");
  SimulationOptions o = options_for(fixed);
  o.t_end = 8;
  o.dt = 0.1;
  expect_same_csv(fixed, single, o, "bdf");
  auto [paper, paper_single] = static_and_single_schedule("paper-sec4.json");
  o = options_for(paper);
  o.t_end = 5;
  o.method = SimulationMethod::expm;
  expect_same_csv(paper, paper_single, o, "expm");
}

/// x(t) at every output time by the product of matrix exponentials, written out here: on each
/// interval [a, b) of the signal, x(t) = expm(A_g (t - a)) x(a).
Eigen::MatrixXd exact_product(const Switching& sw, const SwitchedLoop& loop, const Eigen::VectorXd& x0,
                              const std::vector<double>& times) {
  std::vector<Eigen::MatrixXd> A;
  for (const auto& a : loop.A) A.emplace_back(Eigen::MatrixXd(a));
  Eigen::MatrixXd out(x0.size(), static_cast<Eigen::Index>(times.size()));
  const auto segments = sw.segments(times.back());
  Eigen::VectorXd xa = x0;  // the state at the current segment's start
  std::size_t seg = 0;
  for (std::size_t k = 0; k < times.size(); ++k) {
    while (seg + 1 < segments.size() && segments[seg + 1].start <= times[k]) {
      const SwitchingSegment& s = segments[seg];
      xa = (A[s.graph] * (s.end - s.start)).exp() * xa;
      ++seg;
    }
    out.col(static_cast<Eigen::Index>(k)) = (A[segments[seg].graph] * (times[k] - segments[seg].start)).exp() * xa;
  }
  return out;
}

TEST(Switching, TrajectoryMatchesTheProductOfExponentials) {
  const Scenario s = fixture();
  SimulationOptions o = options_for(s);
  o.t_end = 6.05;  // the grid 0.1 k meets the switches at 0.6 + k and k, and t_end is off-grid
  o.method = SimulationMethod::bdf;
  o.rtol = o.atol = 1e-10;
  const PreparedSimulation prepared = prepare_simulation(s, o);
  ASSERT_TRUE(prepared.switched);
  const std::vector<double> times = output_times(o.t_end, o.dt);
  const Eigen::MatrixXd ref = exact_product(*s.switching, *prepared.switched, prepared.system.initial_state(), times);
  for (const bool exact : {false, true}) {
    CvodeOptions c;
    c.rtol = c.atol = 1e-10;
    auto integ = make_switched_loop_integrator(*prepared.switched, prepared.system.layout(),
                                               switched_intervals(*s.switching, o.t_end), exact, c);
    double diff = 0.0, norm = 0.0;
    const IntegrationResult r =
        integ->integrate(prepared.system.initial_state(), times, [&](std::size_t k, double, const auto& x) {
          diff = std::max(diff, (x - ref.col(static_cast<Eigen::Index>(k))).template lpNorm<Eigen::Infinity>());
          norm = std::max(norm, ref.col(static_cast<Eigen::Index>(k)).template lpNorm<Eigen::Infinity>());
          return true;
        });
    EXPECT_EQ(r.outputs, times.size());
    EXPECT_EQ(r.stats.restarts, 13);  // 6.05 s of a 1 s period switching at 0.6: 13 intervals
    // CVODE at rtol 1e-10 over a few dozen steps per interval: the contract's 1e-8; the exact
    // propagator differs from the hand-written product only by the grouping of the products.
    EXPECT_LT(diff / norm, exact ? 1e-12 : 1e-8) << (exact ? "switched-expm" : "switched-cvode");
  }
  // --verify compares with the same product inside simulate.
  o.verify = true;
  const SimulationSummary summary = simulate(s, prepared, o);
  ASSERT_TRUE(summary.verification);
  EXPECT_LT(summary.verification->relative_error, 1e-8);
  EXPECT_EQ(summary.switches, 12u);
}

/// Eigenvalue moduli of the full monodromy matrix of the assembled loop over one period.
std::vector<double> monodromy_moduli(const Scenario& s, const SwitchedLoop& loop) {
  Eigen::MatrixXd Phi = Eigen::MatrixXd::Identity(loop.A[0].rows(), loop.A[0].cols());
  for (const PeriodInterval& iv : s.switching->period_intervals())
    Phi = (Eigen::MatrixXd(loop.A[iv.graph]) * iv.duration).exp() * Phi;
  const Eigen::EigenSolver<Eigen::MatrixXd> es(Phi, false);
  std::vector<double> out;
  for (Eigen::Index k = 0; k < es.eigenvalues().size(); ++k) out.push_back(std::abs(es.eigenvalues()(k)));
  return out;
}

double nearest(const std::vector<double>& values, double x) {
  double best = INFINITY;
  for (double v : values) best = std::min(best, std::abs(v - x));
  return best;
}

TEST(Switching, RadiiMatchTheFullMonodromyMatrix) {
  for (const double P : {1.0, 4.0}) {
    const Scenario s = fixture_with_period(P);
    SimulationOptions o = options_for(s);
    const PreparedSimulation prepared = prepare_simulation(s, o);
    const PeriodicCertificate& c = *prepared.switched->certificate.periodic;
    const std::vector<double> moduli = monodromy_moduli(s, *prepared.switched);
    // The full monodromy's spectrum is the union of M_eta's and M_theta's (each three times,
    // one per axis), the drones' expm(Abar_ci P) and the exosystem's 1: every radius appears.
    // Simple eigenvalues of a 81 x 81 matrix of norm ~1e2: 1e-9 absolute.
    EXPECT_LT(nearest(moduli, c.rho_eta), 1e-9) << "P = " << P << ", rho_eta " << c.rho_eta;
    EXPECT_LT(nearest(moduli, c.rho_theta), 1e-9) << "P = " << P << ", rho_theta " << c.rho_theta;
    // And none of them outside both (apart from the exosystem's and consensus' 1, to within
    // the sqrt(eps) spread of the exosystem's Jordan block).
    double abscissa = -INFINITY;
    for (const DroneCertificate& d : prepared.certificate->drones) abscissa = std::max(abscissa, d.abscissa);
    const double drones = std::exp(P * abscissa);
    for (double m : moduli) {
      if (std::abs(m - 1.0) > 1e-6) {
        EXPECT_LE(m, std::max({c.rho_eta, c.rho_theta, drones, 1.0}) + 1e-9);
      }
    }
    EXPECT_DOUBLE_EQ(c.rate_theta, std::log(c.rho_theta) / P);
  }
}

TEST(Switching, EachGraphFailsAloneButTheUnionIsConnected) {
  const Scenario s = fixture();
  const SwitchedCertificate c = certify_switching(s, design_network(reference_scenario(s)).riccati, {});
  ASSERT_EQ(c.graphs.size(), 2u);
  EXPECT_FALSE(c.graphs[0].blind_reachable);
  EXPECT_EQ(c.graphs[0].unreachable, std::vector<int>{3});
  EXPECT_FALSE(c.graphs[0].spanning_tree);
  EXPECT_EQ(c.graphs[1].unreachable, std::vector<int>{2});
  EXPECT_TRUE(c.joint.spanning_tree);
  EXPECT_TRUE(c.joint.blind_reachable);
  ASSERT_TRUE(c.periodic);
  EXPECT_TRUE(c.periodic->eigenvalue_one_simple);
  EXPECT_LT(c.periodic->rho_eta, 1.0);
  EXPECT_TRUE(c.periodic->drones_hurwitz);  // vacuously: no drone certificates were given
}

TEST(Switching, ShortPeriodConvergesLongPeriodDoesNot) {
  // Each blind drone is cut off from the seer for part of every period, with its target error
  // growing like t (J_2 nilpotent) while cut off and decaying slowly (mu_theta a = 0.2) while
  // connected: over a long period the growth wins.
  const Scenario fast = fixture_with_period(1.0);
  const Scenario slow = fixture_with_period(12.0);
  SimulationOptions o = options_for(fast);
  o.t_end = 120;
  o.dt = 0.5;
  const SimulationSummary a = simulate(fast, o);
  ASSERT_TRUE(a.switched_certificate);
  EXPECT_LT(a.switched_certificate->rho_theta, 1.0);
  EXPECT_TRUE(a.switched_certificate->converges());
  EXPECT_LT(a.final_error, 1e-3 * a.initial_error);
  const SimulationSummary b = simulate(slow, o);
  ASSERT_TRUE(b.switched_certificate);
  EXPECT_GT(b.switched_certificate->rho_theta, 1.0);
  EXPECT_FALSE(b.switched_certificate->converges());
  EXPECT_TRUE(b.unstable);
  EXPECT_GT(b.final_error, a.initial_error);
}

TEST(Switching, SwitchedBiasMatchesALongRun) {
  // In the fixture nu_M equals the averaged graph's nu; drone 3 also hearing drone 2 in "b"
  // (which still leaves drone 2 unreached there) makes them differ.
  json j = fixture_json();
  j["switching"]["graphs"][1]["edges"].push_back({{"from", 2}, {"to", 3}, {"weight", 1}});
  const Scenario s = parse_scenario(j.dump(), "joint.json");
  ASSERT_EQ(certify_switching(s, design_network(reference_scenario(s)).riccati, {}).graphs[1].unreachable,
            std::vector<int>{2});
  SimulationOptions o = options_for(s);
  o.t_end = 80;
  o.dt = 0.5;
  const SimulationSummary r = simulate(s, o);
  ASSERT_TRUE(r.switched_certificate);
  ASSERT_TRUE(r.bias_predicted_known);
  // The consensus converges like rho_eta^(t / P): by t = 80 to ~1e-11 of its initial spread.
  EXPECT_LT(std::pow(r.switched_certificate->rho_eta, 80.0), 1e-9);
  EXPECT_LT(r.bias_deviation, 1e-7) << "predicted " << r.bias_predicted.transpose();
  // nu_M differs from the reference (averaged) graph's nu: the prediction is the switched one.
  const NetworkCertificate ref = certify_network(reference_scenario(s), 1);
  EXPECT_GT((ref.consensus_bias - r.bias_predicted).lpNorm<Eigen::Infinity>(), 1e-3);
}

TEST(Switching, SampledSingleGraphScheduleEqualsTheStaticRun) {
  auto [fixed, single] = static_and_single_schedule("swarm-6.json");
  SimulationOptions o = options_for(fixed);
  o.t_end = 3;
  o.dt = 0.1;
  o.sample_period = 0.01;
  expect_same_csv(fixed, single, o, "sampled-cvode");
  o.method = SimulationMethod::expm;
  expect_same_csv(fixed, single, o, "sampled-exact");
}

TEST(Switching, SampledLawUsesTheGraphOfEverySample) {
  // Switches at 0.642 + 1.07 c and 1.07 c: none on a sample before t = 5 (5.35 is 107 T), so
  // sigma(kT) is unambiguous; the graph changes at the first sample after each switch.
  const Scenario s = fixture_with_period(1.07);
  const double T = 0.05;
  SimulationOptions o = options_for(s);
  o.t_end = 5;
  o.dt = 0.05;
  o.sample_period = T;
  const PreparedSimulation prepared = prepare_simulation(s, o);
  const SwitchedLoop& loop = *prepared.switched;
  std::vector<Eigen::MatrixXd> Ad;
  for (std::size_t g = 0; g < 2; ++g) {
    const Scenario on = scenario_on_graph(s, g);
    const ClosedLoopSystem sys(on, loop.graphs[g], prepared.certificate->design, Coordinates::physical);
    Ad.push_back(sampled_transition(on, loop.graphs[g], prepared.certificate->design, sys, T));
  }
  const std::vector<double> times = output_times(o.t_end, o.dt);
  std::vector<Eigen::VectorXd> ref{prepared.system.initial_state()};
  for (std::size_t k = 0; k + 1 < times.size(); ++k)
    ref.push_back(Ad[s.switching->graph_at(static_cast<double>(k) * T)] * ref.back());
  const auto intervals = sampled_switched_intervals(*s.switching, o.t_end, T);
  ASSERT_EQ(intervals.size(), 10u);  // 5 s of a 1.07 s period with two graphs
  EXPECT_DOUBLE_EQ(intervals[1].start, 13 * T);  // the switch at 0.642 acts from sample 13 (0.65 s)
  for (const bool exact : {true, false}) {
    CvodeOptions c;
    c.rtol = c.atol = 1e-10;
    auto integ = make_switched_sampled_integrator(s, prepared.certificate->design, loop, T, intervals, exact, c);
    double diff = 0.0, norm = 0.0;
    integ->integrate(ref[0], times, [&](std::size_t k, double, const auto& x) {
      diff = std::max(diff, (x - ref[k]).template lpNorm<Eigen::Infinity>());
      norm = std::max(norm, ref[k].template lpNorm<Eigen::Infinity>());
      return true;
    });
    // exact: the same products grouped alike (rounding only); CVODE at rtol 1e-10: 1e-8.
    EXPECT_LT(diff / norm, exact ? 1e-13 : 1e-8) << (exact ? "sampled-exact" : "sampled-cvode");
  }
  o.verify = true;
  const SimulationSummary summary = simulate(s, prepared, o);
  EXPECT_EQ(summary.integrator, "switched-sampled-exact");
  EXPECT_EQ(summary.switches, 9u);
  ASSERT_TRUE(summary.verification);
  EXPECT_LT(summary.verification->relative_error, 1e-13);
}

TEST(Switching, RunsRefuseWhatTheyCannotDo) {
  const Scenario s = fixture();
  SimulationOptions o = options_for(s);
  o.coords = Coordinates::error;
  EXPECT_THROW(prepare_simulation(s, o), UsageError);
  o = options_for(s);
  o.controller = Controller::feedforward;
  EXPECT_THROW(prepare_simulation(s, o), UsageError);
}

}  // namespace
}  // namespace formpursuit

namespace formpursuit {
namespace {

TEST(SwitchingCli, ExitCodesAndReport) {
  const std::string fixture = test::source_path("tests/data/switching/joint.json");
  const auto robust = test::run_cli("robust " + fixture);
  EXPECT_EQ(robust.exit_code, 3) << robust.err;
  EXPECT_NE(robust.err.find("edges"), std::string::npos) << robust.err;
  const auto coords = test::run_cli("simulate " + fixture + " --coords error --t-end 1");
  EXPECT_EQ(coords.exit_code, 2) << coords.err;
  EXPECT_NE(coords.err.find("physical"), std::string::npos) << coords.err;
  const auto analyze = test::run_cli("analyze " + fixture);
  EXPECT_EQ(analyze.exit_code, 0) << analyze.err;
  EXPECT_NE(analyze.out.find("Switching topologies (model.md section 10): periodic schedule a@0, b@0.6, period 1 s"),
            std::string::npos)
      << analyze.out;
  EXPECT_NE(analyze.out.find("never reached: drones 3"), std::string::npos) << analyze.out;
  EXPECT_NE(analyze.out.find("verdict: the switched swarm converges"), std::string::npos) << analyze.out;
  const auto run = test::run_cli("simulate " + fixture + " --t-end 2");
  EXPECT_EQ(run.exit_code, 0) << run.err;
  EXPECT_NE(run.out.find("switching: periodic schedule a@0, b@0.6, period 1 s; 4 switches up to t = 2 s"),
            std::string::npos)
      << run.out;
  // --switch-seed overrides switching.random.seed; without random switching it is refused.
  json j = fixture_json();
  j["switching"].erase("schedule");
  j["switching"].erase("period");
  j["switching"]["random"] = {{"dwell", 0.5}, {"seed", 3}};
  test::TempFile random_file("switching-random.json");
  {
    std::ofstream out(random_file.path());
    out << j.dump();
  }
  const auto seeded = test::run_cli("simulate " + random_file.path() + " --t-end 2 --switch-seed 5");
  EXPECT_EQ(seeded.exit_code, 0) << seeded.err;
  EXPECT_NE(seeded.out.find("switching: random dwell 0.5 s, seed 5, 2 graphs"), std::string::npos) << seeded.out;
  EXPECT_NE(seeded.out.find("consensus bias predicted eta_c*: none"), std::string::npos) << seeded.out;
  const auto refused = test::run_cli("simulate " + fixture + " --t-end 2 --switch-seed 5");
  EXPECT_EQ(refused.exit_code, 2) << refused.err;
  const auto analyzed = test::run_cli("analyze " + random_file.path());
  EXPECT_EQ(analyzed.exit_code, 0) << analyzed.err;
  EXPECT_NE(analyzed.out.find("random dwell: no closed-form certificate"), std::string::npos) << analyzed.out;
}

}  // namespace
}  // namespace formpursuit
