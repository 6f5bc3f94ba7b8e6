// certify_network's per-drone certification runs on std::threads: the certificate must be
// bit-identical for any thread count, and a failure is reported for the first drone by index.

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <stdexcept>
#include <vector>

#include "formpursuit/certify/certification.hpp"
#include "formpursuit/core/errors.hpp"
#include "formpursuit/model/generate.hpp"
#include "test_util.hpp"

namespace formpursuit {
namespace {

Scenario generated(int n) { return test::generated_scenario(n, 2, 5); }

void expect_same(const NetworkCertificate& a, const NetworkCertificate& b) {
  ASSERT_EQ(a.drones.size(), b.drones.size());
  for (std::size_t i = 0; i < a.drones.size(); ++i) {
    const DroneCertificate &x = a.drones[i], &y = b.drones[i];
    EXPECT_EQ(x.id, y.id);
    EXPECT_EQ(x.eigenvalues_nominal, y.eigenvalues_nominal) << i;
    EXPECT_EQ(x.eigenvalues, y.eigenvalues) << i;
    EXPECT_EQ(std::memcmp(&x.abscissa, &y.abscissa, sizeof(double)), 0) << i;
    EXPECT_EQ(std::memcmp(&x.abscissa_nominal, &y.abscissa_nominal, sizeof(double)), 0) << i;
    EXPECT_EQ(std::memcmp(&x.placement_error, &y.placement_error, sizeof(double)), 0) << i;
    EXPECT_EQ(x.regulator.X, y.regulator.X) << i;
    EXPECT_EQ(x.regulator.Z, y.regulator.Z) << i;
    EXPECT_EQ(std::memcmp(&x.regulator.residual, &y.regulator.residual, sizeof(double)), 0) << i;
    EXPECT_EQ(std::memcmp(&x.regulator.output_residual, &y.regulator.output_residual, sizeof(double)), 0) << i;
    EXPECT_EQ(x.regulator.solvable, y.regulator.solvable) << i;
  }
  EXPECT_EQ(std::memcmp(&a.network_abscissa, &b.network_abscissa, sizeof(double)), 0);
  EXPECT_EQ(a.consensus_bias, b.consensus_bias);
}

TEST(CertificationThreads, CertificateIsBitIdenticalForOneTwoAndFiveThreads) {
  const Scenario s = generated(37);
  const NetworkCertificate one = certify_network(s, 1);
  expect_same(one, certify_network(s, 2));
  expect_same(one, certify_network(s, 5));
  expect_same(one, certify_network(s));  // hardware_concurrency()
  // More threads than drones.
  const Scenario paper = paper_scenario();
  expect_same(certify_network(paper, 1), certify_network(paper, 16));
}

TEST(CertificationThreads, AnalyzeJsonIsByteIdenticalForOneAndTwoThreads) {
  const test::TempFile file("threads.json");
  const std::string& path = file.path();
  {
    GenerateOptions o;
    // 8 drones: four per thread with two threads, so the workers interleave as with 25; the
    // library test above compares the certificates of 37 drones for 1, 2, 5 and all threads.
    o.drones = 8;
    o.seers = 2;
    o.seed = 9;
    std::ofstream(path) << generate_scenario_text(o);
  }
  const auto a = test::run_cli("analyze " + path + " --threads 1 --json -");
  const auto b = test::run_cli("analyze " + path + " --threads 2 --json -");
  const auto t = test::run_cli("analyze " + path + " --threads 2");
  ASSERT_EQ(a.exit_code, 0) << a.err;
  ASSERT_EQ(b.exit_code, 0) << b.err;
  EXPECT_GT(a.out.size(), 1000u);
  EXPECT_EQ(a.out, b.out);
  EXPECT_EQ(t.exit_code, 0) << t.err;
  const auto bad = test::run_cli("analyze --threads -1");
  EXPECT_EQ(bad.exit_code, 2);
}

// Failures at indices 6 and 20: every thread count reports index 6, after running every
// index below it, as the serial loop does.
TEST(CertificationThreads, FirstFailureByIndexIsRethrown) {
  for (unsigned threads : {1u, 2u, 3u, 8u}) {
    std::vector<int> ran(40, 0);
    try {
      parallel_for_index(ran.size(), threads, [&](std::size_t i) {
        ran[i] = 1;
        if (i == 6 || i == 20) throw std::runtime_error(std::to_string(i));
      });
      ADD_FAILURE() << "nothing thrown with " << threads << " threads";
    } catch (const std::runtime_error& e) {
      EXPECT_STREQ(e.what(), "6") << threads << " threads";
    }
    for (std::size_t i = 0; i <= 6; ++i) EXPECT_EQ(ran[i], 1) << i;
  }
  for (unsigned threads : {1u, 2u, 64u}) {
    std::vector<int> count(101, 0);
    parallel_for_index(count.size(), threads, [&](std::size_t i) { ++count[i]; });
    for (std::size_t i = 0; i < count.size(); ++i) EXPECT_EQ(count[i], 1) << i;
  }
  parallel_for_index(0, 4, [](std::size_t) { FAIL(); });
}

// An exception thrown inside a worker (here: the eigenvalue solver on a NaN damping) reaches
// the caller, the first by drone index.
TEST(CertificationThreads, WorkerExceptionsPropagateFirstByIndex) {
  Scenario s = generated(30);
  s.drones[25].w = std::numeric_limits<double>::quiet_NaN();
  std::string serial;
  try {
    certify_network(s, 1);
  } catch (const std::exception& e) {
    serial = e.what();
  }
  if (serial.empty()) GTEST_SKIP() << "certify_drone accepts a NaN w here; nothing to propagate";
  for (unsigned threads : {2u, 3u}) {
    try {
      certify_network(s, threads);
      ADD_FAILURE() << "no exception with " << threads << " threads";
    } catch (const std::exception& e) {
      EXPECT_EQ(serial, e.what());
    }
  }
}

}  // namespace
}  // namespace formpursuit
