// The staged pipeline of run/simulation.hpp (Scenario -> certificate -> assembled loop -> run)
// and the output sinks of run/output_sink.hpp.
//
// Tolerances: none. Every stage is deterministic and the staged entry points run the very same
// computations as the one-call simulate(scenario, options), so summaries must agree bit for bit
// (EXPECT_EQ on doubles). The CSV holds round-trip exact numbers (format_exact), which read
// back to the same double, so the in-memory arrays must equal the parsed CSV bit for bit too.

#include <gtest/gtest.h>

#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "formpursuit/certify/robustness.hpp"
#include "formpursuit/run/output_sink.hpp"
#include "formpursuit/run/simulation.hpp"
#include "test_util.hpp"

namespace formpursuit {
namespace {

std::string temp_path(const std::string& name) {
  return (std::filesystem::temp_directory_path() /
          ("formpursuit-pipeline-test-" + std::to_string(::getpid()) + "-" + name))
      .string();
}

/// A short run of the paper scenario (3 s, 31 outputs); BDF by default, whose step statistics
/// would reveal any difference between two runs.
SimulationOptions short_options(SimulationMethod method = SimulationMethod::bdf) {
  SimulationOptions o;
  o.t_end = 3.0;
  o.dt = 0.1;
  o.method = method;
  o.threads = 1;
  return o;
}

using test::slurp;

void expect_same_metrics(const SimulationSummary& a, const SimulationSummary& b) {
  EXPECT_EQ(a.outputs, b.outputs);
  EXPECT_EQ(a.t_reached, b.t_reached);
  EXPECT_EQ(a.state_dim, b.state_dim);
  EXPECT_EQ(a.integrator, b.integrator);
  EXPECT_EQ(a.initial_error, b.initial_error);
  EXPECT_EQ(a.final_error, b.final_error);
  EXPECT_EQ(a.peak_error, b.peak_error);
  EXPECT_EQ(a.peak_time, b.peak_time);
  EXPECT_EQ(a.settling_time, b.settling_time);
  EXPECT_EQ(a.peak_u, b.peak_u);
  EXPECT_EQ(a.network_abscissa, b.network_abscissa);
  EXPECT_EQ(a.bias_predicted, b.bias_predicted);
  EXPECT_EQ(a.bias_found, b.bias_found);
  EXPECT_EQ(a.bias_deviation, b.bias_deviation);
  EXPECT_EQ(a.stats.steps, b.stats.steps);
  EXPECT_EQ(a.stats.rhs_evals, b.stats.rhs_evals);
  EXPECT_EQ(a.diverged, b.diverged);
}

TEST(Pipeline, SimulateFromCertificateEqualsSimulateFromScenario) {
  const Scenario sc = paper_scenario();
  SimulationOptions o = short_options();
  o.csv_path = temp_path("from-scenario.csv");
  const SimulationSummary direct = simulate(sc, o);
  SimulationOptions o2 = o;
  o2.csv_path = temp_path("from-certificate.csv");
  const SimulationSummary staged = simulate(sc, certify_network(sc, 1), o2);
  expect_same_metrics(direct, staged);
  EXPECT_EQ(slurp(o.csv_path), slurp(o2.csv_path));
  EXPECT_EQ(staged.csv_path, o2.csv_path);
  std::filesystem::remove(o.csv_path);
  std::filesystem::remove(o2.csv_path);
}

TEST(Pipeline, StagedEqualsDirectForEveryLoop) {
  const Scenario sc = paper_scenario();
  const NetworkCertificate cert = certify_network(sc, 1);
  for (auto [coords, controller] : {std::pair{Coordinates::error, Controller::robust},
                                    std::pair{Coordinates::physical, Controller::feedforward}}) {
    SimulationOptions o = short_options();
    o.coords = coords;
    o.controller = controller;
    expect_same_metrics(simulate(sc, o), simulate(sc, cert, o));
  }
}

TEST(Pipeline, PreparedStagesCanRunTwiceIdentically) {
  const Scenario sc = paper_scenario();
  const SimulationOptions o = short_options();
  const PreparedSimulation prepared = prepare_simulation(sc, o);
  expect_same_metrics(simulate(sc, prepared, o), simulate(sc, prepared, o));
}

TEST(Pipeline, PreparedLoopMustMatchTheOptions) {
  const Scenario sc = paper_scenario();
  SimulationOptions o = short_options();
  const PreparedSimulation prepared = prepare_simulation(sc, o);
  o.coords = Coordinates::error;
  MetricsOnlySink sink;
  EXPECT_THROW(simulate(sc, prepared, o, sink), std::invalid_argument);
}

TEST(Pipeline, MemorySinkEqualsCsvValues) {
  const Scenario sc = paper_scenario();
  SimulationOptions o = short_options();
  o.drones_out = std::vector<int>{3, 1};
  o.csv_path = temp_path("memory.csv");
  const PreparedSimulation prepared = prepare_simulation(sc, o);
  const SimulationSummary with_csv = simulate(sc, prepared, o);
  MemorySink memory;
  const SimulationSummary in_memory = simulate(sc, prepared, o, memory);
  expect_same_metrics(with_csv, in_memory);
  EXPECT_TRUE(in_memory.csv_path.empty());

  std::ifstream csv(o.csv_path);
  std::string line;
  ASSERT_TRUE(std::getline(csv, line));
  std::string expected_header = "t";
  for (const auto& c : memory.columns()) expected_header += "," + c;
  EXPECT_EQ(line, expected_header);
  const Eigen::MatrixXd values = memory.values();
  ASSERT_EQ(values.rows(), static_cast<Eigen::Index>(with_csv.outputs));
  ASSERT_EQ(values.cols(), static_cast<Eigen::Index>(2 * 18 + 3));
  for (Eigen::Index k = 0; std::getline(csv, line); ++k) {
    ASSERT_LT(k, values.rows());
    std::stringstream row(line);
    std::string cell;
    std::getline(row, cell, ',');
    EXPECT_EQ(std::strtod(cell.c_str(), nullptr), memory.times()[static_cast<std::size_t>(k)]);
    for (Eigen::Index j = 0; std::getline(row, cell, ','); ++j) {
      ASSERT_LT(j, values.cols());
      EXPECT_EQ(std::strtod(cell.c_str(), nullptr), values(k, j)) << "row " << k << " column " << memory.columns()[j];
    }
  }
  std::filesystem::remove(o.csv_path);
}

TEST(Pipeline, MetricsOnlySinkGivesTheCsvRunsMetrics) {
  const Scenario sc = paper_scenario();
  SimulationOptions o = short_options(SimulationMethod::expm);
  o.csv_path = temp_path("metrics.csv");
  const SimulationSummary with_csv = simulate(sc, o);
  o.csv_path.clear();
  const PreparedSimulation prepared = prepare_simulation(sc, o);
  MetricsOnlySink metrics;
  expect_same_metrics(with_csv, simulate(sc, prepared, o, metrics));
  std::filesystem::remove(temp_path("metrics.csv"));
}

TEST(Pipeline, InterruptedCsvSinkLeavesNoFile) {
  const Scenario sc = paper_scenario();
  SimulationOptions o = short_options();
  o.csv_path = temp_path("interrupted.csv");
  int polls = 0;
  o.cancelled = [&polls] { return ++polls > 3; };
  const SimulationSummary s = simulate(sc, o);
  EXPECT_TRUE(s.interrupted);
  EXPECT_TRUE(s.csv_path.empty());
  EXPECT_FALSE(std::filesystem::exists(o.csv_path));
  for (const auto& entry : std::filesystem::directory_iterator(std::filesystem::temp_directory_path()))
    EXPECT_EQ(entry.path().filename().string().find(".formpursuit-pipeline-test-" + std::to_string(::getpid()) +
                                                    "-interrupted.csv.tmp"),
              std::string::npos);
}

TEST(Pipeline, NetworkModelFromCertificateEqualsModelFromScenario) {
  for (const Scenario& sc : {paper_scenario(), test::load_data_scenario("swarm-6.json")}) {
    const NetworkModel direct = prepare_network_model(sc);
    const NetworkModel staged = prepare_network_model(sc, certify_network(sc, 1));
    EXPECT_EQ(direct.mu_theta_bound, staged.mu_theta_bound);
    EXPECT_EQ(direct.mu_theta_threshold, staged.mu_theta_threshold);
    ASSERT_EQ(direct.size(), staged.size());
    for (double w : {-2.0, 0.0, 0.5, 3.0}) {
      const std::vector<double> ws(direct.size(), w);
      const NetworkAbscissa a = network_abscissa(direct, ws, sc.gains.mu_eta, sc.gains.mu_theta);
      const NetworkAbscissa b = network_abscissa(staged, ws, sc.gains.mu_eta, sc.gains.mu_theta);
      EXPECT_EQ(a.drones, b.drones);
      EXPECT_EQ(a.network, b.network);
    }
  }
}

}  // namespace
}  // namespace formpursuit
