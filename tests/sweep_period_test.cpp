// `sweep --param T`: the sampled loop's spectral radii along the sample period (model.md
// section 9, docs/sampled-data.md), the largest stable T, and --simulate running the
// sampled-data simulation at each period.

#include <gtest/gtest.h>

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "formpursuit/certify/certification.hpp"
#include "formpursuit/loop/sampled_data.hpp"
#include "formpursuit/run/simulation.hpp"
#include "test_util.hpp"

namespace formpursuit {
namespace {

std::string temp_csv(const char* tag) {
  return "/tmp/formpursuit-sweep-T-" + std::string(tag) + "-" + std::to_string(::getpid()) + ".csv";
}

/// The CSV as a header and rows of cells.
struct Csv {
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
  std::size_t column(const std::string& name) const {
    for (std::size_t c = 0; c < header.size(); ++c)
      if (header[c] == name) return c;
    ADD_FAILURE() << "no column " << name;
    return 0;
  }
  double at(std::size_t row, const std::string& name) const { return std::stod(rows.at(row).at(column(name))); }
};

Csv read_period_csv(const std::string& path) {
  std::ifstream f(path);
  Csv csv;
  std::string line;
  bool first = true;
  while (std::getline(f, line)) {
    std::vector<std::string> cells;
    std::stringstream s(line);
    std::string cell;
    while (std::getline(s, cell, ',')) cells.push_back(cell);
    if (first) csv.header = cells, first = false;
    else csv.rows.push_back(cells);
  }
  return csv;
}

TEST(SweepSamplePeriod, TabulatesTheSampledRadiiAndTheLargestStablePeriod) {
  const std::string out = temp_csv("radii");
  // --points is --count's alias.
  const auto r = test::run_cli("sweep --param T --from 0.01 --to 0.04 --points 4 --out " + out);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const Scenario paper = paper_scenario();
  const NetworkCertificate cert = certify_network(paper);
  const Csv csv = read_period_csv(out);
  std::remove(out.c_str());
  ASSERT_EQ(csv.rows.size(), 4u);
  // The contract's columns first, then the radii (extension).
  const std::vector<std::string> expected = {"value", "abscissa_1", "abscissa_2", "abscissa_3", "abscissa_4",
                                             "network_abscissa", "stable", "spectral_radius", "consensus_radius",
                                             "theta_radius", "radius_1", "radius_2", "radius_3", "radius_4"};
  EXPECT_EQ(csv.header, expected);
  for (std::size_t k = 0; k < csv.rows.size(); ++k) {
    const double T = csv.at(k, "value");
    EXPECT_NEAR(T, 0.01 * static_cast<double>(k + 1), 1e-15);
    const SampledStability st = sampled_stability(paper, cert, T);
    // format_exact round trips: the library's radii exactly.
    EXPECT_EQ(csv.at(k, "spectral_radius"), st.spectral_radius);
    EXPECT_EQ(csv.at(k, "theta_radius"), st.theta_radius);
    EXPECT_EQ(csv.at(k, "consensus_radius"), st.consensus_radius);
    for (std::size_t i = 0; i < 4; ++i) {
      const std::string id = std::to_string(i + 1);
      EXPECT_EQ(csv.at(k, "radius_" + id), st.drone_radius[i]);
      EXPECT_NEAR(csv.at(k, "abscissa_" + id), std::log(st.drone_radius[i]) / T, 1e-12);
    }
    // stable = rho < 1 = (network abscissa ln(rho) / T < 0).
    EXPECT_EQ(csv.at(k, "stable"), st.spectral_radius < 1.0 ? 1.0 : 0.0) << "T = " << T;
    EXPECT_EQ(csv.at(k, "network_abscissa") < 0.0, st.spectral_radius < 1.0) << "T = " << T;
  }
  // T_max = 0.0291 s (the Euler theta estimator): 0.01, 0.02 stable; 0.03, 0.04 not.
  EXPECT_EQ(csv.at(1, "stable"), 1.0);
  EXPECT_EQ(csv.at(2, "stable"), 0.0);
  // theta sets the limit: the loop's radius (an eigenvalue of the dense Ad) is the theta
  // block's (from the graph's spectrum) up to the rounding of a 144-state eigenvalue problem.
  EXPECT_NEAR(csv.at(2, "spectral_radius"), csv.at(2, "theta_radius"), 1e-10);
  EXPECT_NE(r.out.find("stable at 2 of 4 points"), std::string::npos) << r.out;
  const std::string key = "largest stable sample period: ";
  const auto at = r.out.find(key);
  ASSERT_NE(at, std::string::npos) << r.out;
  const double T_max = std::stod(r.out.substr(at + key.size()));
  EXPECT_EQ(T_max, largest_stable_period(paper, cert));
  EXPECT_GT(T_max, 0.02);
  EXPECT_LT(T_max, 0.03);
}

// Below 1e-9 s the radii 1 - T |rate| round to 1: such periods are refused, not misjudged.
TEST(SweepSamplePeriod, RejectsNonPositiveAndUnresolvablePeriods) {
  for (const char* range : {"--from 0 --to 0.02", "--from -0.01 --to 0.02", "--from 0.01 --to 0", "--from 1e-12 --to 0.01"}) {
    const auto r = test::run_cli(std::string("sweep --param T --count 3 ") + range);
    EXPECT_EQ(r.exit_code, 2) << range;
    EXPECT_EQ(r.err.rfind("error: --param T: sample periods must be at least 1e-9 s", 0), 0u) << range << ": " << r.err;
    EXPECT_TRUE(r.out.empty()) << "nothing is swept: " << r.out;
  }
}

TEST(SweepSamplePeriod, SimulatesTheSampledLoopAtEveryPeriod) {
  const std::string out = temp_csv("sim");
  // 0.01 and 0.025 divide the paper's dt = 0.05 s and t_end = 60 s.
  const auto r = test::run_cli("sweep --param T --from 0.01 --to 0.025 --count 2 --simulate --out " + out);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const Csv csv = read_period_csv(out);
  std::remove(out.c_str());
  ASSERT_EQ(csv.rows.size(), 2u);
  EXPECT_EQ(csv.header.at(7), "final_error");  // the contract's --simulate columns keep their place
  EXPECT_EQ(csv.header.at(10), "converged");  // the run metrics (run/run_metrics.hpp) follow them
  EXPECT_EQ(csv.header.at(11), "rms_error");
  EXPECT_EQ(csv.header.at(12), "saturated_fraction");  // the last run metric (0: no limits)
  EXPECT_EQ(csv.header.at(13), "spectral_radius");
  for (std::size_t k = 0; k < 2; ++k) {
    SimulationOptions o;
    o.sample_period = csv.at(k, "value");
    const SimulationSummary s = simulate(paper_scenario(), o);
    // The same sampled-data run (CVODE re-initialised per sample), bit for bit.
    EXPECT_EQ(csv.at(k, "final_error"), s.final_error) << "T = " << *o.sample_period;
    EXPECT_EQ(csv.at(k, "peak_u"), s.peak_u);
    ASSERT_TRUE(std::isfinite(s.settling_time));
    EXPECT_EQ(csv.at(k, "settling_time"), s.settling_time);
    EXPECT_EQ(csv.at(k, "converged"), s.metrics.converged ? 1.0 : 0.0);
    EXPECT_EQ(csv.at(k, "rms_error"), s.metrics.rms_error);
  }
  // The sampled loop keeps an O(T) tracking error (docs/sampled-data.md section 4): 0.119 m at
  // T = 0.01, 2.5 times that at T = 0.025 -- not the continuous loop's 3e-7 m.
  EXPECT_NEAR(csv.at(0, "final_error"), 0.119, 0.002);
  EXPECT_NEAR(csv.at(1, "final_error") / csv.at(0, "final_error"), 2.5, 0.1);
}

TEST(SweepSamplePeriod, SimulateNeedsPeriodsThatDivideTheOutputGrid) {
  // The midpoint 0.02 does not divide dt = 0.05.
  const auto r = test::run_cli("sweep --param T --from 0.01 --to 0.03 --count 3 --simulate");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(r.err.rfind("error: --param T --simulate: T = 0.02 does not divide", 0), 0u) << r.err;
  EXPECT_EQ(r.out.find("stable at"), std::string::npos) << r.out;
}

}  // namespace
}  // namespace formpursuit
