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

}  // namespace
}  // namespace formpursuit
