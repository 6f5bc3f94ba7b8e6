// `simulate --export-system DIR`: the exported Matrix Market A, x0, times and the exact
// reference expm(A t) x0 (the files the peer comparison of studies/benchmarks reads).

#include <gtest/gtest.h>
#include <unistd.h>

#include <Eigen/Dense>
#include <Eigen/SparseCore>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>
#include <unsupported/Eigen/MatrixFunctions>
#include <vector>

#include "formpursuit/certify/certification.hpp"
#include "formpursuit/io/system_export.hpp"
#include "formpursuit/run/simulation.hpp"
#include "formpursuit/loop/closed_loop_system.hpp"
#include "formpursuit/model/scenario.hpp"
#include "test_util.hpp"

namespace formpursuit {
namespace {

namespace fs = std::filesystem;

fs::path temp_dir(const std::string& name) {
  return fs::temp_directory_path() / ("formpursuit-export-test-" + std::to_string(::getpid()) + "-" + name);
}

struct MatrixMarket {
  Eigen::Index rows{0}, cols{0}, declared_nonzeros{0};
  std::vector<Eigen::Triplet<double>> entries;
  std::string banner;
};

MatrixMarket read_mtx(const fs::path& path) {
  std::ifstream in(path);
  MatrixMarket m;
  std::getline(in, m.banner);
  std::string line;
  while (std::getline(in, line) && !line.empty() && line[0] == '%') {
  }
  std::istringstream size(line);
  size >> m.rows >> m.cols >> m.declared_nonzeros;
  long r = 0, c = 0;
  double v = 0.0;
  while (in >> r >> c >> v) m.entries.emplace_back(r - 1, c - 1, v);
  return m;
}

std::vector<double> read_column(const fs::path& path) {
  std::ifstream in(path);
  std::vector<double> values;
  double v = 0.0;
  while (in >> v) values.push_back(v);
  return values;
}

std::vector<Eigen::VectorXd> read_rows(const fs::path& path) {
  std::ifstream in(path);
  std::vector<Eigen::VectorXd> rows;
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream ls(line);
    std::vector<double> row;
    double v = 0.0;
    while (ls >> v) row.push_back(v);
    rows.push_back(Eigen::Map<Eigen::VectorXd>(row.data(), static_cast<Eigen::Index>(row.size())));
  }
  return rows;
}

TEST(ExportSystem, PaperScenarioMatchesSummaryAndExactSolution) {
  const fs::path dir = temp_dir("paper");
  fs::remove_all(dir);
  const auto r = test::run_cli("simulate --method bdf --t-end 10 --export-system " + dir.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;

  std::smatch match;
  ASSERT_TRUE(std::regex_search(r.out, match, std::regex(R"(coordinates: physical \((\d+) states\))"))) << r.out;
  const Eigen::Index states = std::stol(match[1]);
  EXPECT_EQ(states, 144);
  ASSERT_TRUE(std::regex_search(r.out, match, std::regex(R"(export: .* \(A\.mtx (\d+) x (\d+), (\d+) nonzeros)"))) << r.out;
  EXPECT_EQ(std::stol(match[1]), states);
  const Eigen::Index summary_nonzeros = std::stol(match[3]);

  const MatrixMarket m = read_mtx(dir / "A.mtx");
  EXPECT_EQ(m.banner, "%%MatrixMarket matrix coordinate real general");
  EXPECT_EQ(m.rows, states);
  EXPECT_EQ(m.cols, states);
  EXPECT_EQ(m.declared_nonzeros, summary_nonzeros);
  EXPECT_EQ(static_cast<Eigen::Index>(m.entries.size()), summary_nonzeros);
  for (const auto& t : m.entries) {
    ASSERT_GE(t.row(), 0);
    ASSERT_LT(t.row(), states);
    ASSERT_GE(t.col(), 0);
    ASSERT_LT(t.col(), states);
    EXPECT_NE(t.value(), 0.0);
  }
  Eigen::SparseMatrix<double> A(states, states);
  A.setFromTriplets(m.entries.begin(), m.entries.end());

  // The exported A is the library's closed loop, bit for bit (format_exact round-trips).
  const Scenario scenario = paper_scenario();
  const NetworkCertificate cert = certify_network(scenario);
  const ClosedLoopSystem system(scenario, cert.graph, cert.design, Coordinates::physical);
  EXPECT_EQ(Eigen::MatrixXd(A), Eigen::MatrixXd(system.A()));

  const std::vector<double> x0v = read_column(dir / "x0.txt");
  ASSERT_EQ(static_cast<Eigen::Index>(x0v.size()), states);
  const Eigen::VectorXd x0 = Eigen::Map<const Eigen::VectorXd>(x0v.data(), states);
  EXPECT_EQ(x0, system.initial_state());

  const std::vector<double> times = read_column(dir / "times.txt");
  ASSERT_EQ(times.size(), 201u);
  EXPECT_EQ(times.front(), 0.0);
  EXPECT_DOUBLE_EQ(times.back(), 10.0);

  const std::vector<Eigen::VectorXd> reference = read_rows(dir / "reference.txt");
  ASSERT_EQ(reference.size(), times.size());
  EXPECT_EQ(reference.front(), x0);
  double max_norm = 0.0;
  for (const auto& row : reference) {
    ASSERT_EQ(row.size(), states);
    max_norm = std::max(max_norm, row.lpNorm<Eigen::Infinity>());
  }
  // One exponential over the whole interval against the stepped propagator's last row.
  const Eigen::MatrixXd E = (Eigen::MatrixXd(A) * times.back()).exp();
  const Eigen::VectorXd x_end = E * x0;
  EXPECT_LT((x_end - reference.back()).lpNorm<Eigen::Infinity>() / max_norm, 1e-9);
  // And the flow really moved: the state at t_end is far from x0.
  EXPECT_GT((reference.back() - x0).lpNorm<Eigen::Infinity>() / max_norm, 1e-2);
  fs::remove_all(dir);
}

TEST(ExportSystem, ErrorCoordinatesExportTheErrorSystem) {
  const fs::path dir = temp_dir("error");
  fs::remove_all(dir);
  const auto r = test::run_cli("simulate --coords error --t-end 1 --export-system " + dir.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const MatrixMarket m = read_mtx(dir / "A.mtx");
  EXPECT_EQ(m.rows, 126);
  EXPECT_EQ(read_column(dir / "x0.txt").size(), 126u);
  EXPECT_EQ(read_rows(dir / "reference.txt").size(), 21u);
  fs::remove_all(dir);
}

TEST(ExportSystem, InvalidDirectoryIsAUsageError) {
  const fs::path file = temp_dir("file");
  { std::ofstream(file) << "not a directory\n"; }
  auto r = test::run_cli("simulate --t-end 1 --export-system " + file.string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("error:"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("not a directory"), std::string::npos) << r.err;
  r = test::run_cli("simulate --t-end 1 --export-system " + (file / "sub").string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("error:"), std::string::npos) << r.err;
  fs::remove(file);

  const fs::path dir = temp_dir("sampled");
  r = test::run_cli("simulate --t-end 1 --sample-period 0.05 --export-system " + dir.string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--sample-period"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir));
}

// The library call behind --export-system: the files hold exactly the run's own loop (the
// prepared system), entry for entry, and x0 bit for bit.
TEST(ExportSystem, LibraryCallWritesThePreparedLoopExactly) {
  const fs::path dir = temp_dir("library");
  fs::remove_all(dir);
  const Scenario scenario = paper_scenario();
  SimulationOptions options = SimulationOptions::from_settings(scenario.simulation);
  options.t_end = 1.0;
  const PreparedSimulation prepared = prepare_simulation(scenario, options);
  const ExportInfo info = export_system(scenario, prepared.system, options, prepare_export_dir(dir.string()));
  EXPECT_EQ(info.dim, prepared.system.dim());
  EXPECT_EQ(info.nonzeros, prepared.system.A().nonZeros());
  EXPECT_EQ(info.outputs, 21u);  // 0, 0.05, ..., 1
  EXPECT_TRUE(info.reference);
  const MatrixMarket m = read_mtx(dir / "A.mtx");
  ASSERT_EQ(static_cast<Eigen::Index>(m.entries.size()), prepared.system.A().nonZeros());
  Eigen::SparseMatrix<double> A(m.rows, m.cols);
  A.setFromTriplets(m.entries.begin(), m.entries.end());
  // format_exact round-trips, so the read-back matrix equals the run's bit for bit.
  EXPECT_EQ((Eigen::MatrixXd(A) - Eigen::MatrixXd(prepared.system.A())).cwiseAbs().maxCoeff(), 0.0);
  const std::vector<double> x0 = read_column(dir / "x0.txt");
  const Eigen::VectorXd expected = prepared.system.initial_state();
  ASSERT_EQ(static_cast<Eigen::Index>(x0.size()), expected.size());
  for (Eigen::Index i = 0; i < expected.size(); ++i) EXPECT_EQ(x0[static_cast<std::size_t>(i)], expected[i]);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace formpursuit
