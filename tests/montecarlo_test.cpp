// Monte Carlo: distributions, counter-based determinism, byte-identical files for any thread
// count, resume after truncation or Ctrl-C, and the summary statistics.

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "formpursuit/core/errors.hpp"
#include "formpursuit/batch/montecarlo.hpp"
#include "test_util.hpp"

namespace formpursuit {
namespace {

using test::slurp;

// Removes the files tmp() handed out once the whole suite has run.
class TempFiles : public ::testing::Environment {
 public:
  static std::vector<std::string>& names() {
    static std::vector<std::string> n;
    return n;
  }
  void TearDown() override {
    for (const auto& name : names()) std::remove(name.c_str()), std::remove((name + ".log").c_str());
  }
};
const auto* const kTempFiles = ::testing::AddGlobalTestEnvironment(new TempFiles);

// Per-process names: several build trees may run the suite at the same time.
std::string tmp(const std::string& name) {
  const std::string path = "/tmp/formpursuit-mc-test-" + std::to_string(::getpid()) + "-" + name + ".csv";
  TempFiles::names().push_back(path);
  return path;
}

// 1000 samples are four chunks of the engine's 256 (batch/montecarlo.cpp): three threads, two
// ranks and every cut of the resume test (mid-row in the third chunk, at a row boundary in the
// second, inside the header, empty) still meet complete chunks and a partial one, all that the
// 3000 samples this used to run exercised, at a third of the cost.
const char* kArgs = "montecarlo --samples 1000 --w-dist uniform:-2:5 --mu-eta-dist normal:3:1 --mu-theta-dist uniform:0:2";

TEST(Distribution, ParsesTheThreeFormsAndKeep) {
  const auto u = Distribution::parse("uniform:-1:2.5", "--w-dist");
  EXPECT_EQ(u.kind, Distribution::Kind::uniform);
  EXPECT_EQ(u.a, -1.0);
  EXPECT_EQ(u.b, 2.5);
  EXPECT_EQ(u.draw(0.5, 0.9, 7.0), 0.75);
  const auto n = Distribution::parse("normal:3:0.5", "--mu-eta-dist");
  EXPECT_EQ(n.kind, Distribution::Kind::normal);
  EXPECT_EQ(n.draw(std::exp(-0.5), 0.0, 7.0), 3.5);  // Box-Muller: sqrt(-2 ln e^-1/2) cos 0 = 1
  EXPECT_EQ(Distribution::parse("fixed:4", "--w-dist").draw(0.1, 0.2, 7.0), 4.0);
  EXPECT_EQ(Distribution::parse("", "--w-dist").draw(0.1, 0.2, 7.0), 7.0);
  EXPECT_EQ(u.describe(), "uniform:-1:2.5");
}

TEST(Distribution, MalformedSpecificationsAreUsageErrors) {
  for (const char* bad : {"uniform:1", "uniform:2:1", "normal:0:-1", "gauss:0:1", "fixed:abc", "fixed:1:2",
                          "uniform:0:inf", "uniform::1", "normal:0:1:2", "fixed", "uniform:0:1x"})
    EXPECT_THROW(Distribution::parse(bad, "--w-dist"), UsageError) << bad;
}

TEST(MonteCarloCli, DistributionErrorsExitWithUsageCode) {
  for (const char* bad : {"--w-dist bogus", "--mu-eta-dist normal:1", "--mu-theta-dist uniform:3:1"}) {
    const auto r = test::run_cli(std::string("montecarlo --samples 5 ") + bad);
    EXPECT_EQ(r.exit_code, 2) << bad;
    EXPECT_EQ(r.err.rfind("error: --", 0), 0u) << r.err;
  }
  EXPECT_EQ(test::run_cli("montecarlo --samples 5 --resume").exit_code, 2);  // --resume needs --out
}

// Thousands of threads fail to start on a normal machine: the count is bounded up front.
TEST(MonteCarloCli, ThreadCountsBeyond4096AreUsageErrors) {
  for (const char* bad : {"--threads 100000", "--threads 4097", "--threads -1"}) {
    const auto r = test::run_cli(std::string("montecarlo --samples 5 ") + bad);
    EXPECT_EQ(r.exit_code, 2) << bad << ": " << r.err;
    EXPECT_NE(r.err.find("0 .. 4096"), std::string::npos) << r.err;
  }
}

TEST(CounterRandom, UniformsAreInTheOpenUnitIntervalAndRoughlyUniform) {
  // 1e5 draws: the mean of U(0,1) has sd 1/sqrt(12e5) ~ 9e-4, of a normal's square (var 2)
  // sd ~ 4.5e-3: 5-sigma bounds.
  double sum = 0.0, sum_z = 0.0, sum_z2 = 0.0;
  const int n = 100000;
  for (int k = 0; k < n; ++k) {
    const double u = counter_uniform(42, static_cast<std::uint64_t>(k), 3, 0);
    ASSERT_GT(u, 0.0);
    ASSERT_LT(u, 1.0);
    sum += u;
    const double z = box_muller(u, counter_uniform(42, static_cast<std::uint64_t>(k), 3, 1));
    sum_z += z, sum_z2 += z * z;
  }
  EXPECT_NEAR(sum / n, 0.5, 5 * 9.2e-4);
  EXPECT_NEAR(sum_z / n, 0.0, 5 * 3.2e-3);
  EXPECT_NEAR(sum_z2 / n, 1.0, 5 * 4.5e-3);
  EXPECT_NE(counter_bits(1, 2, 3, 0), counter_bits(1, 2, 3, 1));
  EXPECT_NE(counter_bits(1, 2, 3, 0), counter_bits(1, 3, 2, 0));
}

TEST(MonteCarlo, SampleDependsOnlyOnSeedAndIndex) {
  MonteCarloSpec spec;
  spec.seed = 9;
  spec.w = Distribution::parse("normal:0.5:1", "--w-dist");
  const Scenario s = paper_scenario();
  const MonteCarloEvaluator a(s, spec), b(s, spec);
  for (std::uint64_t k : {17ULL, 3ULL, 17ULL}) EXPECT_EQ(a.row(a.evaluate(k)), b.row(b.evaluate(k)));
  EXPECT_NE(a.row(a.evaluate(1)), a.row(a.evaluate(2)));
}

TEST(MonteCarloCli, SameSeedSameBytesAndThreadCountDoesNotMatter) {
  const auto one = test::run_cli(std::string(kArgs) + " --seed 5 --threads 1 --out " + tmp("t1"));
  const auto two = test::run_cli(std::string(kArgs) + " --seed 5 --threads 2 --out " + tmp("t2"));
  const auto again = test::run_cli(std::string(kArgs) + " --seed 5 --threads 3 --out " + tmp("t3"));
  ASSERT_EQ(one.exit_code, 0) << one.err;
  ASSERT_EQ(two.exit_code, 0) << two.err;
  ASSERT_EQ(again.exit_code, 0) << again.err;
  const std::string a = slurp(tmp("t1"));
  EXPECT_EQ(std::count(a.begin(), a.end(), '\n'), 1001);
  EXPECT_EQ(a.rfind("sample,w_1,w_2,w_3,w_4,mu_eta,mu_theta,abscissa_1,abscissa_2,abscissa_3,abscissa_4,"
                    "network_abscissa,stable\n0,",
                    0),
            0u);
  EXPECT_EQ(a, slurp(tmp("t2")));
  EXPECT_EQ(a, slurp(tmp("t3")));
  EXPECT_NE(one.out.find("95 % Wilson interval"), std::string::npos) << one.out;
  const auto other = test::run_cli(std::string(kArgs) + " --seed 6 --out " + tmp("t4"));
  EXPECT_NE(a, slurp(tmp("t4")));
}

// Truncates `path` to `bytes`.
void truncate_to(const std::string& path, std::uintmax_t bytes) { std::filesystem::resize_file(path, bytes); }

TEST(MonteCarloCli, ResumeCompletesATruncatedFileWithoutRepeatingOrLosingRows) {
  ASSERT_EQ(test::run_cli(std::string(kArgs) + " --out " + tmp("full")).exit_code, 0);
  const std::string full = slurp(tmp("full"));
  const std::size_t header_end = full.find('\n') + 1;
  // Mid-row, exactly at a row boundary, inside the header, and an empty file.
  for (std::uintmax_t cut : {full.size() * 3 / 5, full.find('\n', full.size() / 3) + 1, header_end - 5,
                             std::size_t{0}}) {
    std::filesystem::copy_file(tmp("full"), tmp("cut"), std::filesystem::copy_options::overwrite_existing);
    std::filesystem::copy_file(tmp("full") + ".digest", tmp("cut") + ".digest",
                               std::filesystem::copy_options::overwrite_existing);
    truncate_to(tmp("cut"), cut);
    const auto r = test::run_cli(std::string(kArgs) + " --threads 2 --resume --out " + tmp("cut"));
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_EQ(slurp(tmp("cut")), full) << "cut at " << cut;
  }
  // Already complete: nothing to add.
  ASSERT_EQ(test::run_cli(std::string(kArgs) + " --resume --out " + tmp("cut")).exit_code, 0);
  EXPECT_EQ(slurp(tmp("cut")), full);
}

// One flipped digit in a middle row: exit 2 naming its line (docs/robustness.md, the digest file).
TEST(MonteCarloCli, ResumeNamesTheLineOfAFlippedDigit) {
  const std::string path = tmp("flip");
  ASSERT_EQ(test::run_cli("montecarlo --samples 1000 --w-dist uniform:-2:5 --out " + path).exit_code, 0);
  std::string bytes = slurp(path);
  std::size_t at = 0;
  for (int line = 1; line < 300; ++line) at = bytes.find('\n', at) + 1;  // line 300: sample 298
  const std::size_t digit = bytes.find_first_of("123456789", bytes.find(',', at) + 1);
  bytes[digit] = bytes[digit] == '9' ? '8' : static_cast<char>(bytes[digit] + 1);
  std::ofstream(path, std::ios::binary) << bytes;
  const auto r = test::run_cli("montecarlo --samples 1000 --w-dist uniform:-2:5 --resume --out " + path);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(r.err.rfind("error: --resume: " + path + " line 300 was changed", 0), 0u) << r.err;
  std::remove(path.c_str());
  std::remove((path + ".digest").c_str());
}

TEST(MonteCarloCli, ResumeRefusesAFileFromOtherOptions) {
  ASSERT_EQ(test::run_cli(std::string(kArgs) + " --seed 3 --out " + tmp("other")).exit_code, 0);
  truncate_to(tmp("other"), slurp(tmp("other")).size() / 2);
  const auto seed = test::run_cli(std::string(kArgs) + " --seed 4 --resume --out " + tmp("other"));
  EXPECT_EQ(seed.exit_code, 2);
  EXPECT_NE(seed.err.find("differs"), std::string::npos) << seed.err;
  const auto header = test::run_cli(std::string(kArgs) + " --seed 3 --simulate --resume --out " + tmp("other"));
  EXPECT_EQ(header.exit_code, 2);
  EXPECT_NE(header.err.find("header"), std::string::npos) << header.err;
}

TEST(MonteCarloCli, InterruptKeepsEveryFinishedRowAndExits130) {
  const std::string path = tmp("sigint");
  std::remove(path.c_str());
  // Far more samples than the run gets; SIGINT must stop it with a clean prefix. The signal
  // goes only once a data row exists: the handler is installed before the first row, and a
  // background job of a non-interactive shell starts with SIGINT ignored, so an early signal
  // (a slow start under ASan on a loaded machine) would be lost and the run would go on for
  // hours. `timeout` bounds the whole thing, so a lost signal fails the test instead.
  const std::string cmd = "timeout -k 10 300 sh -c '" + std::string(FORMPURSUIT_BINARY) +
                          " montecarlo --samples 50000000 --w-dist uniform:-2:5 --threads 2 --out " + path +
                          " >/dev/null 2>&1 & pid=$!; i=0; while [ $i -lt 1200 ]; do"
                          " [ \"$(wc -l 2>/dev/null < " + path + " || echo 0)\" -ge 3 ] && break;"
                          " sleep 0.1; i=$((i+1)); done; kill -INT $pid; wait $pid'";
  const int status = std::system(cmd.c_str());
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 130);
  const std::string text = slurp(path);
  ASSERT_FALSE(text.empty());
  EXPECT_EQ(text.back(), '\n');
  const auto rows = std::count(text.begin(), text.end(), '\n') - 1;
  ASSERT_GT(rows, 0);
  // The kept rows are exactly those of an uninterrupted run of that length.
  const std::string ref = tmp("sigint-ref");
  ASSERT_EQ(test::run_cli("montecarlo --samples " + std::to_string(rows) + " --w-dist uniform:-2:5 --out " + ref).exit_code,
            0);
  EXPECT_EQ(text, slurp(ref));
}

TEST(MonteCarloMpi, TwoRanksWriteTheSameFileAsOneProcess) {
  if (std::system("command -v mpirun >/dev/null 2>&1") != 0) GTEST_SKIP() << "mpirun not installed";
  const std::string mpi = tmp("mpi"), serial = tmp("mpi-serial");
  // `timeout`: a stuck MPI launch (no usable transport) fails the test instead of hanging CI.
  const std::string cmd = "timeout -k 10 300 mpirun --allow-run-as-root --oversubscribe -n 2 " + std::string(FORMPURSUIT_BINARY) + " " +
                          kArgs + " --out " + mpi + " >" + mpi + ".log 2>&1";
  const int status = std::system(cmd.c_str());
  const std::string log = slurp(mpi + ".log");
  if (log.find("MPI: 2 ranks") == std::string::npos) GTEST_SKIP() << "built without MPI: " << log;
  ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << log;
  ASSERT_EQ(test::run_cli(std::string(kArgs) + " --threads 1 --out " + serial).exit_code, 0);
  EXPECT_EQ(slurp(mpi), slurp(serial));
}

TEST(Statistics, WilsonIntervalMatchesAHandComputation) {
  // 8 of 10, z = 1.959963984540054: p = 0.8, centre (p + z^2/20) / (1 + z^2/10) = 0.71667...,
  // half-width z sqrt(p(1-p)/10 + z^2/400) / (1 + z^2/10) = 0.22658... (computed by hand and
  // checked in Python).
  const WilsonInterval w = wilson_interval(8, 10);
  EXPECT_NEAR(w.lo, 0.49016247153664183, 1e-14);
  EXPECT_NEAR(w.hi, 0.9433178485456247, 1e-14);
  const WilsonInterval zero = wilson_interval(0, 20);
  EXPECT_EQ(zero.lo, 0.0);
  EXPECT_NEAR(zero.hi, 0.16112515805281938, 1e-14);
  const WilsonInterval none = wilson_interval(0, 0);
  EXPECT_EQ(none.lo, 0.0);
  EXPECT_EQ(none.hi, 1.0);
}

TEST(Statistics, QuantilesInterpolateBetweenOrderStatistics) {
  const std::vector<double> v{1.0, 2.0, 3.0, 4.0};
  EXPECT_DOUBLE_EQ(quantile(v, 0.5), 2.5);
  EXPECT_DOUBLE_EQ(quantile(v, 0.05), 1.15);
  EXPECT_DOUBLE_EQ(quantile(v, 1.0), 4.0);
  EXPECT_TRUE(std::isnan(quantile(std::vector<double>{}, 0.5)));
  const std::vector<SampleOutcome> outcomes{{0, -0.5, true}, {1, 0.2, false}, {2, -0.1, true}};
  const MonteCarloSummary s = summarize(outcomes);
  EXPECT_EQ(s.stable, 2u);
  ASSERT_TRUE(s.worst.has_value());
  EXPECT_EQ(*s.worst, 1u);
  EXPECT_DOUBLE_EQ(s.margin_q50, 0.1);
}

}  // namespace
}  // namespace formpursuit
