// P(converged) in the montecarlo summary (extensions.md section 4, model.md section 11): the
// runs' converged column counted, with its 95 % Wilson interval, after a resume too.

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <sstream>
#include <string>

#include <unistd.h>

#include "formpursuit/batch/montecarlo.hpp"
#include "formpursuit/batch/resume_file.hpp"
#include "formpursuit/model/scenario.hpp"
#include "test_util.hpp"

namespace formpursuit {
namespace {

constexpr double kZ = 1.959963984540054;  // the 97.5 % normal quantile wilson_interval uses

TEST(MonteCarloConverged, SummaryCountsTheRunsWithTheirWilsonInterval) {
  SummaryAccumulator acc;
  for (std::uint64_t k = 0; k < 4; ++k) {
    acc.add({k, -0.1, true});
    acc.add_run(true);
  }
  const MonteCarloSummary all = acc.finish();
  EXPECT_EQ(all.runs, 4u);
  EXPECT_EQ(all.converged, 4u);
  EXPECT_EQ(all.p_converged, 1.0);
  // Closed form for k = n: centre - half = n / (n + z^2) (the square root is z / (2n) / (1 + z^2/n)),
  // hi = 1. Rounding: a few ulps of the interval's arithmetic, hence 1e-15.
  EXPECT_NEAR(all.converged_interval.lo, 4.0 / (4.0 + kZ * kZ), 1e-15);
  EXPECT_EQ(all.converged_interval.hi, 1.0);
  // 1 of 4: p = 1/4, the general formula, by hand.
  SummaryAccumulator some;
  for (std::uint64_t k = 0; k < 4; ++k) {
    some.add({k, -0.1, true});
    some.add_run(k == 2);
  }
  const MonteCarloSummary s = some.finish();
  const double n = 4, p = 0.25, z2 = kZ * kZ, d = 1 + z2 / n;
  const double centre = (p + z2 / (2 * n)) / d, half = kZ * std::sqrt(p * (1 - p) / n + z2 / (4 * n * n)) / d;
  EXPECT_EQ(s.converged, 1u);
  EXPECT_EQ(s.p_converged, 0.25);
  EXPECT_NEAR(s.converged_interval.lo, centre - half, 1e-15);
  EXPECT_NEAR(s.converged_interval.hi, centre + half, 1e-15);
  // Without runs: nan and [0, 1].
  SummaryAccumulator none;
  none.add({0, -0.1, true});
  const MonteCarloSummary z = none.finish();
  EXPECT_EQ(z.runs, 0u);
  EXPECT_TRUE(std::isnan(z.p_converged));
}

TEST(MonteCarloRmsError, MeanSdAndIntervalOfTheRunsInClosedForm) {
  SummaryAccumulator acc;
  const double rms[] = {1.0, 2.0, std::nan(""), 4.0, HUGE_VAL};
  for (std::uint64_t k = 0; k < 5; ++k) {
    acc.add({k, -0.1, true});
    acc.add_run(true, rms[k]);
  }
  const MonteCarloSummary s = acc.finish();
  EXPECT_EQ(s.runs, 5u);
  EXPECT_EQ(s.rms_runs, 3u);  // the nan run (a rejected sample) is left out, the inf one counted apart
  EXPECT_EQ(s.rms_infinite, 1u);
  // mean 7/3; squared deviations 16/9 + 1/9 + 25/9 = 42/9 over n - 1 = 2: sd = sqrt(7/3).
  // Welford's update rounds differently from the two-pass formula: a few ulps, hence 1e-15.
  EXPECT_NEAR(s.rms_mean, 7.0 / 3.0, 1e-15);
  EXPECT_NEAR(s.rms_sd, std::sqrt(7.0 / 3.0), 1e-15);
  const double half = kZ * std::sqrt(7.0 / 3.0) / std::sqrt(3.0);
  EXPECT_NEAR(s.rms_ci_lo, 7.0 / 3.0 - half, 1e-14);
  EXPECT_NEAR(s.rms_ci_hi, 7.0 / 3.0 + half, 1e-14);
  // One run: no spread, no interval.
  SummaryAccumulator one;
  one.add({0, -0.1, true});
  one.add_run(true, 0.5);
  const MonteCarloSummary o = one.finish();
  EXPECT_EQ(o.rms_mean, 0.5);
  EXPECT_TRUE(std::isnan(o.rms_sd) && std::isnan(o.rms_ci_lo) && std::isnan(o.rms_ci_hi));
  // Per unit sigma_p: only with noise (sigma_p > 0) and no actuator limit (the clipped loop is
  // not linear in its noise).
  Scenario paper = paper_scenario();
  EXPECT_FALSE(rms_per_sigma(s, paper));
  paper.noise = NoiseSettings{};
  paper.noise->sigma_p = 0.25;
  const auto c = rms_per_sigma(s, paper);
  ASSERT_TRUE(c);
  EXPECT_EQ(c->per_sigma, s.rms_mean / 0.25);
  EXPECT_EQ(c->lo, s.rms_ci_lo / 0.25);
  EXPECT_EQ(c->hi, s.rms_ci_hi / 0.25);
  paper.limits.u_max = 300.0;
  EXPECT_FALSE(rms_per_sigma(s, paper));
}

std::string converged_tmp(const std::string& name) {
  return (std::filesystem::temp_directory_path() / ("formpursuit-mcconv-" + std::to_string(::getpid()) + "-" + name))
      .string();
}

/// The converged column of a montecarlo CSV: (converged, rows).
std::pair<int, int> count_converged(const std::string& csv) {
  std::istringstream in(csv);
  std::string line;
  std::getline(in, line);
  const auto header = csv_fields(line);
  std::size_t column = 0;
  while (header[column] != "converged") ++column;
  int converged = 0, rows = 0;
  while (std::getline(in, line)) {
    ++rows;
    converged += csv_fields(line)[column] == "1";
  }
  return {converged, rows};
}

TEST(MonteCarloConvergedCli, TextSummaryMatchesTheColumnAndSurvivesAResume) {
  // The paper scenario with w_i ~ N(0.5, 1), partly outside the robustness sets: a mix of converging
  // and non-converging runs (seed 2: 6 of 8 converge).
  const std::string args = "montecarlo --samples 8 --seed 2 --w-dist normal:0.5:1 --simulate --threads 2";
  const std::string full = converged_tmp("full.csv"), cut = converged_tmp("cut.csv");
  const auto r = test::run_cli(args + " --out " + full);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto [converged, rows] = count_converged(test::slurp(full));
  ASSERT_EQ(rows, 8);
  EXPECT_GT(converged, 0);
  EXPECT_LT(converged, 8);
  const double p = converged / 8.0;
  std::ostringstream line;
  line << "P(converged) = " << p << " (" << converged << " of 8 runs";
  EXPECT_NE(r.out.find(line.str()), std::string::npos) << r.out;
  const std::size_t at = r.out.find("P(converged)");
  ASSERT_NE(at, std::string::npos);
  const std::string summary_line = r.out.substr(at, r.out.find('\n', at) - at);
  const std::size_t rms_at = r.out.find("rms_error: mean ");
  ASSERT_NE(rms_at, std::string::npos) << r.out;
  const std::string rms_line = r.out.substr(rms_at, r.out.find('\n', rms_at) - rms_at);
  // Resumed after four rows: the resumed rows' converged column is read back.
  const std::string text = test::slurp(full);
  std::size_t end = 0;
  for (int k = 0; k < 5; ++k) end = text.find('\n', end) + 1;
  std::filesystem::copy_file(full, cut, std::filesystem::copy_options::overwrite_existing);
  std::filesystem::copy_file(full + ".digest", cut + ".digest", std::filesystem::copy_options::overwrite_existing);
  std::filesystem::resize_file(cut, end);
  const auto resumed = test::run_cli(args + " --resume --out " + cut);
  ASSERT_EQ(resumed.exit_code, 0) << resumed.err;
  EXPECT_NE(resumed.out.find(summary_line), std::string::npos) << resumed.out;
  // The resumed rows' rms_error is read back exactly: the same mean and interval, bit for bit.
  EXPECT_NE(resumed.out.find(rms_line), std::string::npos) << resumed.out;
  EXPECT_EQ(test::slurp(cut), text);
  // Without --simulate: no P(converged) line.
  const auto plain = test::run_cli("montecarlo --samples 8 --seed 2 --w-dist normal:0.5:1");
  EXPECT_EQ(plain.out.find("P(converged)"), std::string::npos) << plain.out;
  for (const std::string& f : {full, cut, full + ".digest", cut + ".digest"}) std::filesystem::remove(f);
}

}  // namespace
}  // namespace formpursuit
