// Properties of whole runs: accuracy against the exact solution, convergence of the paper
// and swarm-6 scenarios, the consensus bias, agreement of the two coordinate systems, the
// unstable case, and the CSV / CLI contract of `simulate`.

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "formpursuit/model/generate.hpp"
#include "formpursuit/run/simulation.hpp"
#include "test_util.hpp"

namespace formpursuit {
namespace {

SimulationOptions paper_options(SimulationMethod method, Coordinates coords = Coordinates::physical) {
  SimulationOptions o;  // the paper's block: t_end 60, dt 0.05, rtol = atol = 1e-10
  o.method = method;
  o.coords = coords;
  o.verify = true;
  return o;
}

/// The paper scenario with drone 1's w replaced.
std::string paper_with_w1(double w) {
  std::string text(embedded_paper_scenario());
  const std::string from = "\"id\": 1, \"k_nominal\": 1, \"w\": 0.5";
  const auto at = text.find(from);
  EXPECT_NE(at, std::string::npos);
  std::ostringstream to;
  to << "\"id\": 1, \"k_nominal\": 1, \"w\": " << w;
  return text.replace(at, from.size(), to.str());
}

std::string temp_path(const std::string& name) {
  return (std::filesystem::temp_directory_path() / ("formpursuit-sim-test-" + std::to_string(::getpid()) + "-" + name))
      .string();
}

// CVODE at rtol = atol = 1e-10 against expm(A t) x0 at all 1201 outputs: the contract's
// relative error (max_k ||x - xref||_inf / max_k ||xref||_inf) is below 1e-8 for both
// families. Measured 3-5e-10; 1e-8 leaves room for the global error growing to ~100 rtol.
TEST(Simulation, PaperMatchesExpmWithin1e8ForBdfAndAdams) {
  for (SimulationMethod m : {SimulationMethod::bdf, SimulationMethod::adams}) {
    const SimulationSummary s = simulate(paper_scenario(), paper_options(m));
    ASSERT_TRUE(s.verification);
    EXPECT_LT(s.verification->relative_error, 1e-8) << to_string(m);
    EXPECT_EQ(s.outputs, 1201u);
    EXPECT_EQ(s.integrator, m == SimulationMethod::bdf ? "cvode-bdf" : "cvode-adams");
  }
}

// model.md section 7: every tracking error goes from 146 m to below 1e-6 m by t = 60 s
// (measured 3.2e-7 m, the exact solution's own value); the issue asks for 1e-5 m.
TEST(Simulation, PaperTrackingErrorBelow1e5AtSixtySeconds) {
  const SimulationSummary s = simulate(paper_scenario(), paper_options(SimulationMethod::automatic));
  EXPECT_EQ(s.integrator, "expm");  // auto: 144 states is below auto_expm_states (300)
  EXPECT_DOUBLE_EQ(s.initial_error, 146.0);
  EXPECT_EQ(s.t_reached, 60.0);
  EXPECT_LT(s.final_error, 1e-5);
  EXPECT_FALSE(s.unstable);
  EXPECT_FALSE(s.diverged);
  ASSERT_TRUE(std::isfinite(s.settling_time));
  EXPECT_GT(s.settling_time, 0.0);
  EXPECT_LT(s.settling_time, 60.0);
}

// eta_i - p_i -> eta_c* = -p_1(0) = (0, 0, -350) for every drone: the consensus error
// decays like exp(-mu_eta t) = exp(-180) at t = 60, so only rounding of eta and p
// (|p| ~ 700 m, eps |p| ~ 1e-13 per operation) remains; 1e-9 m is generous.
// --method auto takes the exact propagator at or below auto_expm_states (a one-drone swarm:
// 36 states, where it is ~6x faster than CVODE, docs/performance.md section 5) and agrees with
// CVODE BDF at rtol 1e-10 to the same 1e-8 as --verify does.
TEST(Simulation, AutoTakesTheExactPropagatorForSmallSystems) {
  GenerateOptions g;
  g.drones = 1;
  g.seers = 1;
  const Scenario one = generate_scenario(g);
  SimulationOptions o = SimulationOptions::from_settings(one.simulation);
  o.t_end = 20.0;
  o.verify = true;
  const SimulationSummary exact = simulate(one, o);
  EXPECT_EQ(exact.state_dim, 36);
  EXPECT_EQ(exact.integrator, "expm");
  o.method = SimulationMethod::bdf;
  const SimulationSummary bdf = simulate(one, o);
  EXPECT_EQ(bdf.integrator, "cvode-bdf");
  ASSERT_TRUE(bdf.verification);
  EXPECT_LT(bdf.verification->relative_error, 1e-8);
  EXPECT_NEAR(exact.final_error, bdf.final_error, 1e-6 * std::max(1.0, exact.initial_error));
}

TEST(Simulation, PaperConsensusBiasIsMinus350InZ) {
  const SimulationSummary s = simulate(paper_scenario(), paper_options(SimulationMethod::bdf));
  EXPECT_EQ(s.bias_predicted, Eigen::Vector3d(0, 0, -350));
  ASSERT_EQ(s.bias_found.size(), 4u);
  for (const auto& b : s.bias_found) EXPECT_LE((b - Eigen::Vector3d(0, 0, -350)).lpNorm<Eigen::Infinity>(), 1e-9);
  EXPECT_LE(s.bias_deviation, 1e-9);
}

// The two coordinate systems describe one trajectory. Propagated exactly, their e_i agree
// to rounding (model.md: 3e-12 m; bound 1e-10 m). Integrated by CVODE at rtol = atol =
// 1e-12, each run's state is within ~1e-11 relative of exact (measured 8e-12), i.e. within
// ~1e-11 x 600 m = 6e-9 m absolute, so their e_i agree within 1e-8 m.
TEST(Simulation, ErrorAndPhysicalCoordinatesAgreeOnTrackingErrors) {
  SimulationOptions exact = paper_options(SimulationMethod::expm, Coordinates::error);
  const SimulationSummary se = simulate(paper_scenario(), exact);
  ASSERT_TRUE(se.verification && se.verification->max_abs_e_vs_physical_run);
  EXPECT_LT(*se.verification->max_abs_e_vs_physical_run, 1e-10);

  SimulationOptions cvode = paper_options(SimulationMethod::bdf, Coordinates::error);
  cvode.rtol = cvode.atol = 1e-12;
  const SimulationSummary sc = simulate(paper_scenario(), cvode);
  ASSERT_TRUE(sc.verification && sc.verification->max_abs_e_vs_physical_run);
  EXPECT_LT(*sc.verification->max_abs_e_vs_physical_run, 1e-8);
  EXPECT_LT(sc.verification->relative_error, 1e-9);
  EXPECT_EQ(sc.state_dim, 126);
}

// A seer with w_1 = -5 (true damping -4) puts Abar_c1 far outside its robustness set: the
// network abscissa is positive, the run diverges, stops at the million-fold growth guard,
// and still succeeds (exit 0) saying `unstable` — a finding, not an error.
TEST(Simulation, UnstableScenarioDivergesAndSaysSoWithExitZero) {
  const std::string scenario = temp_path("unstable.json"), csv = temp_path("unstable.csv");
  std::ofstream(scenario) << paper_with_w1(-5.0);
  const test::CommandResult r = test::run_cli("simulate " + scenario + " --out " + csv);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("unstable"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("diverged"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("not settled"), std::string::npos) << r.out;
  EXPECT_TRUE(std::filesystem::exists(csv));  // the rows up to the divergence, complete
  const SimulationSummary s = simulate(parse_scenario(paper_with_w1(-5.0)), SimulationOptions{});
  EXPECT_GE(s.network_abscissa, 0.0);
  EXPECT_TRUE(s.unstable && s.diverged);
  EXPECT_GT(s.peak_error, 1e3 * 146.0);  // grew far beyond the initial 146 m
  std::filesystem::remove(scenario);
  std::filesystem::remove(csv);
}

// A large w_1 = 5 (true damping 6) is outside drone 1's robustness set too, but barely
// (abscissa +0.07): the trajectory grows slowly, no guard fires, the run reaches t_end and
// the summary still says unstable.
TEST(Simulation, MildlyUnstableScenarioRunsToTheEnd) {
  const SimulationSummary s = simulate(parse_scenario(paper_with_w1(5.0)), SimulationOptions{});
  EXPECT_TRUE(s.unstable);
  EXPECT_FALSE(s.diverged);
  EXPECT_EQ(s.t_reached, 60.0);
  EXPECT_GT(s.final_error, 1.0);
}

// The second scenario (6 drones, order-2 target, two seers): converges, and CVODE matches
// expm within 1e-8 (measured 3e-9).
TEST(Simulation, Swarm6Converges) {
  const Scenario sc = test::load_data_scenario("swarm-6.json");
  SimulationOptions o = SimulationOptions::from_settings(sc.simulation);
  o.verify = true;
  const SimulationSummary s = simulate(sc, o);
  EXPECT_FALSE(s.unstable);
  EXPECT_LT(s.final_error, 1e-5);
  EXPECT_LE(s.bias_deviation, 1e-9);
  ASSERT_TRUE(s.verification);
  EXPECT_LT(s.verification->relative_error, 1e-8);
}

std::vector<std::vector<std::string>> read_csv(const std::string& path) {
  std::ifstream in(path);
  std::vector<std::vector<std::string>> rows;
  std::string line;
  while (std::getline(in, line)) {
    std::vector<std::string> cells;
    std::stringstream ls(line);
    std::string cell;
    while (std::getline(ls, cell, ',')) cells.push_back(cell);
    rows.push_back(cells);
  }
  return rows;
}

// The CSV contract: header, one row per k dt (exact), %.17g round-trip numbers, the chosen
// drones in ascending id order, and a settling time consistent with the e columns.
TEST(Simulation, CsvFollowsTheContract) {
  const std::string csv = temp_path("paper.csv");
  SimulationOptions o;
  o.csv_path = csv;
  o.drones_out = std::vector<int>{4, 2};
  const SimulationSummary s = simulate(paper_scenario(), o);
  const auto rows = read_csv(csv);
  ASSERT_EQ(rows.size(), 1202u);
  const std::vector<std::size_t> idx{1, 3};  // ids 2 and 4, ascending
  EXPECT_EQ(rows[0].size(), 1u + 2u * 18u + 3u);
  std::string header;
  for (std::size_t k = 0; k < rows[0].size(); ++k) header += (k ? "," : "") + rows[0][k];
  EXPECT_EQ(header, csv_header(paper_scenario(), idx));
  EXPECT_EQ(rows[0][1], "p2_x");
  EXPECT_EQ(rows[0][19], "p4_x");
  EXPECT_EQ(rows[0].back(), "r0_z");
  for (std::size_t k = 1; k < rows.size(); ++k) EXPECT_EQ(std::stod(rows[k][0]), double(k - 1) * 0.05);
  // Drone 2's e at t = 0: (97, 0, 154) - (100, 0, 300) - (-100, 0, 0) = (97, 0, -146).
  EXPECT_EQ(rows[1][10], "97");
  EXPECT_EQ(rows[1][12], "-146");
  // Settling: after it, every row's max|e| of ALL drones is <= 1.46 m; rows for 2 and 4 suffice
  // to check the condition holds for them, and the summary's value lies on the grid.
  ASSERT_TRUE(std::isfinite(s.settling_time));
  for (std::size_t k = 1; k < rows.size(); ++k) {
    const double t = std::stod(rows[k][0]);
    if (t < s.settling_time) continue;
    for (std::size_t c : {10u, 11u, 12u, 28u, 29u, 30u}) EXPECT_LE(std::abs(std::stod(rows[k][c])), 1.46) << t;
  }
  std::filesystem::remove(csv);
}

TEST(Simulation, NoTemporaryFileIsLeftBehind) {
  const std::string dir = temp_path("dir");
  std::filesystem::create_directories(dir);
  SimulationOptions o;
  o.t_end = 1.0;
  o.csv_path = dir + "/run.csv";
  simulate(paper_scenario(), o);
  std::size_t files = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir)) {
    ++files;
    EXPECT_EQ(e.path().filename(), "run.csv");
  }
  EXPECT_EQ(files, 1u);
  std::filesystem::remove_all(dir);
}

TEST(SimulateCommand, RejectsInvalidOptionsWithExitTwoAndWritesNothing) {
  const std::string csv = temp_path("never.csv");
  for (const char* bad : {"--dt 0", "--dt -1", "--rtol 0", "--t-end -5", "--method rk4", "--coords polar",
                          "--drones-out 9", "--drones-out 1,,2", "--controller feedforward --coords error",
                          "--sample-period 0", "--sample-period 0.01 --dt 2 --t-end 1", "--sample-period 0.01 --coords error",
                          "--sample-period 0.01 --controller feedforward", "--dt 1e-30",
                          "--method expm --t-end 1e9", "--sample-period 1e-7"}) {
    const test::CommandResult r = test::run_cli(std::string("simulate ") + bad + " --out " + csv);
    EXPECT_EQ(r.exit_code, 2) << bad << ": " << r.err;
    EXPECT_EQ(r.err.rfind("error: ", 0), 0u) << bad << ": " << r.err;
    EXPECT_FALSE(std::filesystem::exists(csv)) << bad;
  }
}

TEST(SimulateCommand, SummaryHasTheContractLines) {
  const test::CommandResult r = test::run_cli("simulate --t-end 5 --verify");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  for (const char* key : {"max|e| final:", "max|e| peak:", "settling time", "consensus bias predicted eta_c*:",
                          "network abscissa:", "integrator statistics:", "verify relative error vs expm:", "wall time:"})
    EXPECT_NE(r.out.find(key), std::string::npos) << key << "\n" << r.out;
  EXPECT_NE(r.out.find(" stable"), std::string::npos);
  EXPECT_TRUE(r.err.empty()) << r.err;  // no progress output when stderr is not a terminal
}

}  // namespace
}  // namespace formpursuit
