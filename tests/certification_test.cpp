// Properties of the certification: regulator equations, internal-model principle,
// theta-error spectrum and threshold, consensus bias, network abscissa.

#include <gtest/gtest.h>

#include <cmath>
#include <unsupported/Eigen/KroneckerProduct>

#include "formpursuit/certify/certification.hpp"
#include "formpursuit/design/closed_loop.hpp"
#include "formpursuit/model/exosystem.hpp"
#include "test_util.hpp"

namespace formpursuit {
namespace {

TEST(Certification, PaperConsensusBiasIsMinusP1) {
  const NetworkCertificate c = certify_network(paper_scenario());
  EXPECT_EQ(c.consensus_bias, Eigen::Vector3d(0, 0, -350));
}

TEST(Certification, PaperEveryDroneRobustAtItsW) {
  const NetworkCertificate c = certify_network(paper_scenario());
  EXPECT_TRUE(c.all_robust());
  EXPECT_LT(c.network_abscissa, 0.0);
  EXPECT_TRUE(c.warnings.empty());
}

// The internal-model principle: C X - Pi_i = 0 for EVERY w that keeps Abar_ci Hurwitz.
TEST(Certification, OutputResidualVanishesWheneverAbarIsHurwitz) {
  for (const Scenario& s : {paper_scenario(), test::load_data_scenario("swarm-6.json")}) {
    const NetworkDesign net = design_network(s);
    for (std::size_t i = 0; i < s.drones.size(); ++i) {
      int hurwitz = 0;
      for (double w = -3.0; w <= 3.0; w += 0.25) {
        const double k = s.drones[i].k_nominal;
        if (spectral_abscissa(sorted_eigenvalues(Abar_c(net.drones[i], k, w))) >= 0.0) continue;
        ++hurwitz;
        const RegulatorSolution r = solve_regulator(net.drones[i], k, w);
        ASSERT_TRUE(r.solvable);
        // Bartels-Stewart is backward stable; X has entries of order 1-10 here, so
        // residuals of 1e-10 are rounding of well-separated spectra.
        EXPECT_LT(r.residual, 1e-10) << "drone " << s.drones[i].id << " w " << w;
        EXPECT_LT(r.output_residual, 1e-10) << "drone " << s.drones[i].id << " w " << w;
      }
      EXPECT_GT(hurwitz, 4) << "drone " << s.drones[i].id;
    }
  }
}

TEST(Certification, RegulatorSolutionSatisfiesTheSylvesterEquationDirectly) {
  const Scenario s = paper_scenario();
  const NetworkDesign net = design_network(s);
  const auto& d = net.drones[1];
  const RegulatorSolution r = solve_regulator(d, 2.0, 0.5);
  Eigen::MatrixXd S(r.X.rows() + r.Z.rows(), r.X.cols());
  S << r.X, r.Z;
  Eigen::MatrixXd rhs = Eigen::MatrixXd::Zero(S.rows(), S.cols());
  rhs.bottomRows(d.controller_dim()) = d.Gin * d.leader.Pi_i;
  const double residual = (Abar_c(d, 2.0, 0.5) * S - S * d.leader.Ups_i - rhs).norm();
  EXPECT_LT(residual, 1e-10);
  EXPECT_NEAR(residual, r.residual, 1e-12);
}

Eigen::MatrixXd dense_theta_error(const NetworkCertificate& c, int order, double mu) {
  const Eigen::MatrixXd Ups = target_Ups(order), Pi = target_Pi(order);
  const Eigen::MatrixXd L1 = Eigen::MatrixXd(c.graph.L1);
  const Eigen::MatrixXd I = Eigen::MatrixXd::Identity(L1.rows(), L1.rows());
  return Eigen::kroneckerProduct(I, Ups).eval() - mu * Eigen::kroneckerProduct(L1, c.design.riccati.F * Pi).eval();
}

TEST(Certification, ThetaErrorAbscissaEqualsDenseMatrixAbscissa) {
  for (const Scenario& s : {paper_scenario(), test::load_data_scenario("swarm-6.json")}) {
    const NetworkCertificate c = certify_network(s);
    const double dense = spectral_abscissa(sorted_eigenvalues(dense_theta_error(c, s.target.order, s.gains.mu_theta)));
    // The block formula is exact; the dense eigenvalues are perturbed by rounding of
    // (defective-free) blocks of order 1: 1e-9 absolute is ample.
    EXPECT_NEAR(c.theta_error_abscissa, dense, 1e-9) << s.name;
  }
}

TEST(Certification, MuThetaThresholdIsZeroForRampTarget) {
  // n = 1: s^2 + c f1 s + c f2 is Hurwitz for every c > 0, so every mu_theta > 0 works.
  const NetworkCertificate c = certify_network(paper_scenario());
  EXPECT_EQ(c.mu_theta_threshold, 0.0);
  EXPECT_DOUBLE_EQ(c.mu_theta_bound, 1.0);
}

TEST(Certification, MuThetaThresholdMatchesRouthForOrderTwo) {
  // n = 2, real lambda: s^3 + c f1 s^2 + c f2 s + c f3 is Hurwitz iff c > f3 / (f1 f2)
  // (Routh), with f = (1 + sqrt2, 1 + sqrt2, 1): threshold = 1 / ((1 + sqrt2)^2 lambda_min).
  const RiccatiSolution r = solve_target_riccati(2);
  const std::vector<std::complex<double>> lambdas{{0.5, 0.0}, {2.0, 0.0}};
  const double expected = 1.0 / (std::pow(1.0 + std::sqrt(2.0), 2) * 0.5);
  // zggev crossings are accurate to a few ulps of the pencil's scale.
  EXPECT_NEAR(mu_theta_threshold(lambdas, r, 2), expected, 1e-10 * expected);
  EXPECT_GT(theta_error_abscissa(lambdas, r, 2, expected * (1 - 1e-6)), 0.0);
  EXPECT_LT(theta_error_abscissa(lambdas, r, 2, expected * (1 + 1e-6)), 0.0);
}

TEST(Certification, MuThetaThresholdSeparatesStableFromUnstableOnSecondScenario) {
  const Scenario s = test::load_data_scenario("swarm-6.json");
  const NetworkCertificate c = certify_network(s);
  const double t = c.mu_theta_threshold;
  ASSERT_GT(t, 0.0);
  ASSERT_TRUE(std::isfinite(t));
  auto abscissa = [&](double mu) {
    return spectral_abscissa(sorted_eigenvalues(dense_theta_error(c, s.target.order, mu)));
  };
  EXPECT_GT(abscissa(t * 0.99), 0.0);
  for (double f : {1.01, 2.0, 10.0, 100.0}) EXPECT_LT(abscissa(t * f), 0.0) << f;
}

TEST(Certification, MuThetaBelowThresholdIsInfeasible) {
  Scenario s = test::load_data_scenario("swarm-6.json");
  const double t = certify_network(s).mu_theta_threshold;
  s.gains.mu_theta = 0.5 * t;
  EXPECT_THROW(certify_network(s), DesignError);
}

TEST(Certification, GainBelowSufficientBoundButHurwitzWarns) {
  Scenario s = paper_scenario();
  s.gains.mu_theta = 0.5;  // below 1/delta(L1) = 1, but n = 1 is stable for every mu > 0
  const NetworkCertificate c = certify_network(s);
  ASSERT_EQ(c.warnings.size(), 1u);
  EXPECT_NE(c.warnings[0].find("sufficient bound"), std::string::npos);
  EXPECT_LT(c.theta_error_abscissa, 0.0);
}

TEST(Certification, WOutsideRobustnessSetIsAFindingNotAnError) {
  Scenario s = paper_scenario();
  s.drones[0].w = -5.0;  // true damping k = -4: the drone itself is unstable
  const NetworkCertificate c = certify_network(s);
  EXPECT_FALSE(c.drones[0].robust());
  EXPECT_FALSE(c.all_robust());
  EXPECT_GE(c.network_abscissa, 0.0);
}

TEST(Certification, NetworkAbscissaIsTheLargestBlockAbscissa) {
  const NetworkCertificate c = certify_network(paper_scenario());
  double expected = std::max(c.theta_error_abscissa, -3.0 * 1.0);  // mu_eta = 3, L's nonzero eigenvalues {1, 1, 2}
  for (const auto& d : c.drones) expected = std::max(expected, d.abscissa);
  EXPECT_EQ(c.network_abscissa, expected);
  EXPECT_DOUBLE_EQ(c.consensus_abscissa, -3.0);
}

// The ramp target's per-axis block [[-c f0, 1], [-c f1, 0]] (c = mu lambda) has the closed form
// chi(s) = s^2 + c f0 s + c f1; its larger real part in long double, with the slow root in the
// cancellation-free form -2 c f1 / (c f0 + sqrt(disc)).
long double ramp_block_abscissa(long double f0, long double f1, long double c) {
  const long double disc = c * c * f0 * f0 - 4.0L * c * f1;
  if (disc < 0.0L) return -c * f0 / 2.0L;
  return -2.0L * c * f1 / (c * f0 + std::sqrt(disc));
}

// Issue 10 item 6: mu_theta 1e16, 1e17 and 1e50 were refused as "not Hurwitz" while 1e18
// passed; the true abscissa stays near -1/sqrt(3). The verdict and the abscissa now agree with
// the long-double closed form for every mu_theta. The closed form loses nothing but the
// rounding of f (a few ulps) and of c: 1e-12 relative is ample; the eigen-solver of the block
// erred by eps * c f0 absolutely (~2 at 1e16).
TEST(Certification, ThetaErrorVerdictIsStableAtLargeMuTheta) {
  const Scenario paper = paper_scenario();
  const NetworkCertificate base = certify_network(paper);
  const long double f0 = base.design.riccati.F(0, 0), f1 = base.design.riccati.F(3, 0);
  for (double mu : {1.0, 1e3, 1e6, 1.01e6, 1e8, 1e16, 1e17, 1e18, 1e50, 1e300}) {
    long double expected = -1e300L;
    for (const auto& lambda : base.graph.L1_eigenvalues)
      expected = std::max(expected, ramp_block_abscissa(f0, f1, static_cast<long double>(mu) * lambda.real()));
    const double a = theta_error_abscissa(base.graph.L1_eigenvalues, base.design.riccati, 1, mu);
    EXPECT_NEAR(a, static_cast<double>(expected), 1e-12 * std::abs(static_cast<double>(expected))) << mu;
    Scenario s = paper;
    s.gains.mu_theta = mu;
    NetworkCertificate c;
    ASSERT_NO_THROW(c = certify_network(s)) << mu;
    EXPECT_LT(c.theta_error_abscissa, 0.0) << mu;
    EXPECT_EQ(c.mu_theta_threshold, 0.0) << mu;
    if (mu >= 1e8) {
      EXPECT_NEAR(c.theta_error_abscissa, -1.0 / std::sqrt(3.0), 1e-6) << mu;
    }
  }
}

// Order 2 (companion path of the deflated polynomial): as mu -> inf the slow roots tend to
// the zeros of q(s) = (1 + sqrt2) s^2 + (1 + sqrt2) s + 1, a complex pair with real part -1/2;
// the fast root -mu lambda f0 is far left. At c ~ 1e50 the O(1/c) correction is invisible.
TEST(Certification, ThetaErrorSlowRootsTendToTheZerosOfQ) {
  const RiccatiSolution r = solve_target_riccati(2);
  const std::vector<std::complex<double>> lambdas{{0.5, 0.0}, {2.0, 0.0}};
  EXPECT_NEAR(theta_error_abscissa(lambdas, r, 2, 1e50), -0.5, 1e-12);
  EXPECT_NEAR(theta_error_abscissa(lambdas, r, 2, 1e20), -0.5, 1e-12);
  // Just below and above the switch to the closed form (|c| max f = 1e6) both agree with the
  // dense block to its own accuracy (eps * 1e6 ~ 2e-10).
  for (double mu : {0.99e6 / (2.0 * (1 + std::sqrt(2.0))), 1.01e6 / (2.0 * (1 + std::sqrt(2.0)))}) {
    const double closed = theta_error_abscissa(lambdas, r, 2, mu);
    Eigen::MatrixXd J = Eigen::MatrixXd::Zero(3, 3);
    J(0, 1) = J(1, 2) = 1.0;
    double dense = -1e300;
    for (const auto& l : lambdas) {
      Eigen::MatrixXd M = J;
      for (int k = 0; k < 3; ++k) M(k, 0) -= mu * l.real() * r.F(3 * k, 0);
      dense = std::max(dense, spectral_abscissa(sorted_eigenvalues(M)));
    }
    EXPECT_NEAR(closed, dense, 1e-8) << mu;
  }
}

// Only mu lambda enters the blocks: scaling the edge weights by s scales the threshold by 1/s,
// exactly up to rounding, even at s = 1e300 (the pencil is built for lambda / |lambda|).
TEST(Certification, MuThetaThresholdScalesWithTheWeights) {
  const RiccatiSolution r = solve_target_riccati(2);
  const double expected = 1.0 / (std::pow(1.0 + std::sqrt(2.0), 2) * 0.5);
  for (double scale : {1.0, 1e-100, 1e100, 1e300}) {
    const std::vector<std::complex<double>> lambdas{{0.5 * scale, 0.0}, {2.0 * scale, 0.0}};
    const double t = mu_theta_threshold(lambdas, r, 2);
    ASSERT_TRUE(std::isfinite(t)) << scale;
    EXPECT_NEAR(t * scale, expected, 1e-10 * expected) << scale;
  }
}

// An edge weight of 1e300 gave "threshold mu_theta > inf"; it is certified correctly now
// (threshold 0, abscissa -1/sqrt(3)), and a gain whose product with the weights overflows is
// refused naming gains.mu_theta.
TEST(Certification, HugeEdgeWeightsAreCertifiedOrRefused) {
  Scenario s = paper_scenario();
  for (auto& e : s.edges) e.weight = 1e300;
  const NetworkCertificate c = certify_network(s);
  EXPECT_EQ(c.mu_theta_threshold, 0.0);
  EXPECT_NEAR(c.theta_error_abscissa, -1.0 / std::sqrt(3.0), 1e-9);
  s.gains.mu_theta = 1e10;
  try {
    certify_network(s);
    FAIL() << "expected DesignError";
  } catch (const DesignError& e) {
    EXPECT_NE(std::string(e.what()).find("gains.mu_theta = 10000000000"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("overflows"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace formpursuit
