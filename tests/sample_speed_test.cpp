// Per-sample speed of `montecarlo --simulate` and `sweep --simulate` (issue 15 item 5, second
// step): the nominal certificate computed once and handed to every sample's certificate, the
// AVX2 panel kernel of the structured propagator, the exponential shared by equal axes, and the
// allocator setting of batch runs. Each of them keeps the numbers bit for bit: the tests
// compare with the pre-change path (kept as the reference overloads) and with CSV files the
// previous binary wrote.

#include <gtest/gtest.h>

#include <unsupported/Eigen/MatrixFunctions>

#include <bit>
#include <cstdint>
#include <random>
#include <stdexcept>

#include "formpursuit/batch/montecarlo.hpp"
#include "formpursuit/certify/certification.hpp"
#include "formpursuit/certify/robustness.hpp"
#include "formpursuit/core/errors.hpp"
#include "formpursuit/loop/closed_loop_system.hpp"
#include "formpursuit/model/lag.hpp"
#include "formpursuit/ode/structured_propagator.hpp"
#include "test_util.hpp"

namespace formpursuit {
namespace {

using Eigen::Index;
using Eigen::MatrixXd;
using Eigen::VectorXd;

/// Bit-for-bit equality of two doubles (tells -0 from +0 and compares NaN payloads).
bool speed_same_bits(double a, double b) { return std::bit_cast<std::uint64_t>(a) == std::bit_cast<std::uint64_t>(b); }

void speed_expect_same_bits(const MatrixXd& a, const MatrixXd& b, const std::string& what) {
  ASSERT_EQ(a.rows(), b.rows()) << what;
  ASSERT_EQ(a.cols(), b.cols()) << what;
  for (Index i = 0; i < a.size(); ++i) EXPECT_TRUE(speed_same_bits(a.data()[i], b.data()[i])) << what << " entry " << i;
}

void speed_expect_same_eigenvalues(const std::vector<std::complex<double>>& a, const std::vector<std::complex<double>>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t k = 0; k < a.size(); ++k) {
    EXPECT_TRUE(speed_same_bits(a[k].real(), b[k].real()));
    EXPECT_TRUE(speed_same_bits(a[k].imag(), b[k].imag()));
  }
}

void speed_expect_same_certificate(const NetworkCertificate& a, const NetworkCertificate& b) {
  ASSERT_EQ(a.drones.size(), b.drones.size());
  for (std::size_t i = 0; i < a.drones.size(); ++i) {
    const DroneCertificate &x = a.drones[i], &y = b.drones[i];
    EXPECT_EQ(x.id, y.id);
    speed_expect_same_eigenvalues(x.eigenvalues_nominal, y.eigenvalues_nominal);
    speed_expect_same_eigenvalues(x.eigenvalues, y.eigenvalues);
    EXPECT_TRUE(speed_same_bits(x.tau, y.tau));
    EXPECT_TRUE(speed_same_bits(x.abscissa_nominal, y.abscissa_nominal));
    EXPECT_TRUE(speed_same_bits(x.abscissa, y.abscissa));
    EXPECT_TRUE(speed_same_bits(x.placement_error, y.placement_error));
    speed_expect_same_bits(x.regulator.X, y.regulator.X, "X");
    speed_expect_same_bits(x.regulator.Z, y.regulator.Z, "Z");
    speed_expect_same_bits(x.regulator.Xa, y.regulator.Xa, "Xa");
    EXPECT_TRUE(speed_same_bits(x.regulator.residual, y.regulator.residual));
    EXPECT_TRUE(speed_same_bits(x.regulator.output_residual, y.regulator.output_residual));
    EXPECT_EQ(x.regulator.solvable, y.regulator.solvable);
  }
  EXPECT_TRUE(speed_same_bits(a.mu_theta_bound, b.mu_theta_bound));
  EXPECT_TRUE(speed_same_bits(a.mu_theta_threshold, b.mu_theta_threshold));
  EXPECT_TRUE(speed_same_bits(a.theta_error_abscissa, b.theta_error_abscissa));
  EXPECT_TRUE(speed_same_bits(a.consensus_abscissa, b.consensus_abscissa));
  EXPECT_TRUE(speed_same_bits(a.network_abscissa, b.network_abscissa));
  for (Index k = 0; k < 3; ++k) EXPECT_TRUE(speed_same_bits(a.consensus_bias(k), b.consensus_bias(k)));
  EXPECT_EQ(a.warnings, b.warnings);
  EXPECT_EQ(a.nominal_failures(), b.nominal_failures());
}

// The sample's certificate from the model's nominal part is the full certificate, bit for bit:
// the base scenario, other w_i (inside and outside W_i), mu_eta, mu_theta (below the
// sufficient bound: a warning), an inner-loop lag, and a design that is not certified.
TEST(SampleSpeed, NominalCertificateGivesTheSameCertificateBitForBit) {
  const NetworkModel model = prepare_network_model(paper_scenario());
  const Scenario& base = model.scenario;
  std::vector<Scenario> variants{base,
                                 with_parameters(base, std::vector<double>{0.3, 0.7, -1.5, 6.0}, 2.0, 25.0),
                                 with_parameters(base, std::vector<double>{0.0, 0.0, 0.0, 0.0}, 5.0, 0.5),
                                 with_lag(with_parameters(base, std::vector<double>{0.4, 0.5, 0.6, 0.35}, 3.0, 20.0), 0.05)};
  for (const Scenario& v : variants)
    speed_expect_same_certificate(certify_network(v, model.graph, model.design, model.nominal, 1),
                            certify_network(v, model.graph, model.design, 1));
  // The model built from a certificate hands on the same nominal part.
  const NetworkModel from_cert = prepare_network_model(base, certify_network(base, 1));
  speed_expect_same_certificate(certify_network(variants[1], from_cert.graph, from_cert.design, from_cert.nominal, 1),
                          certify_network(variants[1], model.graph, model.design, 1));

  const Scenario uncertified = load_scenario(test::uncertified_scenario_path());
  const NetworkModel bad = prepare_network_model(uncertified);
  const NetworkCertificate a = certify_network(uncertified, bad.graph, bad.design, bad.nominal, 1);
  EXPECT_FALSE(a.certified());
  speed_expect_same_certificate(a, certify_network(uncertified, bad.graph, bad.design, 1));
}

// A mu_theta that leaves the theta-error matrix unstable: the same DesignError, word for word.
TEST(SampleSpeed, NominalCertificateRefusesAnUnstableMuThetaWithTheSameMessage) {
  const NetworkModel model = prepare_network_model(paper_scenario());
  const Scenario v = with_parameters(model.scenario, std::vector<double>{0.5, 0.5, 0.5, 0.5}, 3.0, -1.0);  // threshold 0: only mu_theta <= 0 fails
  std::string full, staged;
  try {
    certify_network(v, model.graph, model.design, 1);
  } catch (const DesignError& e) {
    full = e.what();
  }
  try {
    certify_network(v, model.graph, model.design, model.nominal, 1);
  } catch (const DesignError& e) {
    staged = e.what();
  }
  EXPECT_FALSE(full.empty());
  EXPECT_EQ(staged, full);
}

// A nominal part of another design point is refused, not silently used.
TEST(SampleSpeed, NominalCertificateOfAnotherScenarioIsRefused) {
  const NetworkModel model = prepare_network_model(paper_scenario());
  Scenario other = model.scenario;
  other.drones[1].k_nominal += 0.25;
  EXPECT_THROW(certify_network(other, model.graph, model.design, model.nominal, 1), std::invalid_argument);
  NominalCertificate short_one = model.nominal;
  short_one.drones.pop_back();
  EXPECT_THROW(certify_network(model.scenario, model.graph, model.design, short_one, 1), std::invalid_argument);
}

// The AVX2 panel kernel against Eigen's product, bit for bit, on every panel shape the
// propagator makes (1 .. 20 rows, 1 .. 60 columns) with exact zeros and signed zeros among the
// entries; and the propagator's step with the kernel equals its portable step.
TEST(SampleSpeed, Avx2PanelKernelIsBitIdenticalToEigen) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-2.0, 2.0);
  for (Index rows = 1; rows <= 20; ++rows)
    for (Index cols : {1, 2, 3, 5, 8, 13, 16, 31, 52, 60}) {
      MatrixXd P(rows, cols);
      VectorXd x(cols);
      for (Index k = 0; k < P.size(); ++k) P.data()[k] = k % 5 == 0 ? 0.0 : k % 7 == 0 ? -0.0 : u(rng) * std::exp(u(rng) * 10);
      for (Index k = 0; k < cols; ++k) x(k) = k % 4 == 0 ? -0.0 : u(rng);
      VectorXd fast(rows), portable(rows);
      structured_panel_product(P, x.data(), fast.data(), true);
      structured_panel_product(P, x.data(), portable.data(), false);
      const VectorXd eigen = P * x;
      speed_expect_same_bits(fast, eigen, "kernel vs Eigen");
      speed_expect_same_bits(portable, eigen, "portable vs Eigen");
    }
}

// The shared exponential of equal axes and the kernel change no bit of expm(A h): the
// propagator's blocks equal those of each subsystem's own exponential (the dense reference of
// tests/structured_propagator_test.cpp checks the mathematics; this checks the sharing).
TEST(SampleSpeed, SharedAxisExponentialIsTheSubsystemsOwn) {
  const Scenario s = paper_scenario();
  for (Coordinates c : {Coordinates::physical, Coordinates::error}) {
    const ClosedLoopSystem loop(s, analyze_graph(s), design_network(s), c);
    StructuredPropagator p(loop.A());
    p.select(0.05);
    const MatrixXd E = p.dense();
    const MatrixXd A(loop.A());
    for (const auto& w : p.structure().subsystems) {
      std::vector<Index> closure = w.inputs;
      closure.insert(closure.end(), w.states.begin(), w.states.end());
      const auto m = static_cast<Index>(closure.size());
      MatrixXd Ass(m, m);
      for (Index r = 0; r < m; ++r)
        for (Index q = 0; q < m; ++q) Ass(r, q) = A(closure[static_cast<std::size_t>(r)], closure[static_cast<std::size_t>(q)]);
      const MatrixXd F = (Ass * 0.05).exp();
      const auto inputs = static_cast<Index>(w.inputs.size());
      // Every entry of row r up to the end of its SCC lies inside the row's panel.
      for (Index r = 0; r < static_cast<Index>(w.states.size()); ++r)
        for (Index q = 0; q < inputs + w.column_end[static_cast<std::size_t>(r)]; ++q)
          EXPECT_TRUE(speed_same_bits(E(w.states[static_cast<std::size_t>(r)], closure[static_cast<std::size_t>(q)]), F(inputs + r, q)));
    }
  }
}

// Two subsystems with equal A_SS (one source driving two copies of a chain) share one
// exponential: their blocks are the same bits, and expm(A h) is still right (the dense
// exponential: both exact to rounding, 1e-14 relative on entries of order 1).
TEST(SampleSpeed, EqualSubsystemsShareTheirExponential) {
  MatrixXd D = MatrixXd::Zero(5, 5);
  D(0, 0) = -1.0;                                       // the source s' = -s
  D(1, 0) = 1.0, D(1, 1) = -2.0, D(2, 1) = 1.0, D(2, 2) = -3.0;  // x1' = s - 2 x1, x2' = x1 - 3 x2
  D(3, 0) = 1.0, D(3, 3) = -2.0, D(4, 3) = 1.0, D(4, 4) = -3.0;  // the same chain again
  const SparseMatrixCSR A = D.sparseView();
  StructuredPropagator p(A);
  ASSERT_EQ(p.structure().subsystems.size(), 2u);
  p.select(0.5);
  const MatrixXd E = p.dense(), reference = (D * 0.5).exp();
  EXPECT_LT((E - reference).cwiseAbs().maxCoeff(), 1e-14);
  for (Index r = 0; r < 2; ++r)
    for (Index c = 0; c < 2; ++c) EXPECT_TRUE(speed_same_bits(E(1 + r, 1 + c), E(3 + r, 3 + c)));
  EXPECT_TRUE(speed_same_bits(E(1, 0), E(3, 0)));
  EXPECT_TRUE(speed_same_bits(E(2, 0), E(4, 0)));
}

// Nothing of one sample leaks into the next: the same samples evaluated in two orders (and by
// two evaluators) give the same rows, bit for bit.
TEST(SampleSpeed, SamplesInAnyOrderGiveTheSameRows) {
  MonteCarloSpec spec;
  spec.seed = 9;
  spec.w = Distribution::parse("uniform:0.3:0.7", "--w-dist");
  spec.mu_theta = Distribution::parse("uniform:15:25", "--mu-theta-dist");
  spec.simulate = true;
  const MonteCarloEvaluator forward(paper_scenario(), spec), backward(paper_scenario(), spec);
  std::vector<std::vector<double>> a, b(4);
  for (std::uint64_t k = 0; k < 4; ++k) a.push_back(forward.evaluate(k).simulation->values());
  for (std::uint64_t k = 4; k-- > 0;) b[k] = backward.evaluate(k).simulation->values();
  for (std::uint64_t k = 4; k-- > 0;) {
    const std::vector<double> again = forward.evaluate(k).simulation->values();
    ASSERT_EQ(again.size(), a[k].size());
    for (std::size_t j = 0; j < a[k].size(); ++j) {
      EXPECT_TRUE(speed_same_bits(a[k][j], b[k][j])) << k << ' ' << j;
      EXPECT_TRUE(speed_same_bits(a[k][j], again[j])) << k << ' ' << j;
    }
  }
}

// The CSV files the previous binary wrote (tests/data/batch, made before this change with the
// commands below) are written again byte for byte.
TEST(SampleSpeed, BatchCsvIsByteIdenticalToThePreviousBinary) {
  {
    const test::TempFile out("sample-speed-mc.csv");
    const auto r = test::run_cli("montecarlo --samples 6 --seed 5 --w-dist uniform:0.3:0.7 --mu-theta-dist uniform:15:25 "
                                 "--simulate --threads 2 --out " + out.path());
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_EQ(test::slurp(out.path()), test::slurp(test::source_path("tests/data/batch/montecarlo-simulate-seed5.csv")));
  }
  {
    const test::TempFile out("sample-speed-sweep.csv");
    const auto r = test::run_cli("sweep --param w_3 --from 0.2 --to 0.8 --count 4 --simulate --out " + out.path());
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_EQ(test::slurp(out.path()), test::slurp(test::source_path("tests/data/batch/sweep-w3-simulate.csv")));
  }
}

}  // namespace
}  // namespace formpursuit
