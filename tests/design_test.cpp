// Properties of the per-drone design: Theta, internal model, gains and Abar_ci(0).

#include <gtest/gtest.h>

#include <cmath>
#include <unsupported/Eigen/KroneckerProduct>

#include "formpursuit/certify/certification.hpp"
#include "formpursuit/design/closed_loop.hpp"
#include "formpursuit/design/design.hpp"
#include "test_util.hpp"

namespace formpursuit {
namespace {

TEST(Design, PaperThetaIsClosedFormKronI3) {
  const NetworkDesign net = design_network(paper_scenario());
  const double r3 = std::sqrt(3.0);
  const Eigen::Matrix2d theta = (Eigen::Matrix2d() << r3, 1, 1, r3).finished();
  const Eigen::MatrixXd expected = Eigen::kroneckerProduct(theta, Eigen::Matrix3d::Identity());
  // The Schur-based solution is backward stable; entries of order 1 agree to rounding.
  EXPECT_LT((net.riccati.Theta - expected).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(Design, PaperMinimalPolynomialIsL4PlusQuarterL2) {
  const NetworkDesign net = design_network(paper_scenario());
  for (const auto& d : net.drones) {
    ASSERT_EQ(d.imodel.m, 4);
    const Eigen::VectorXd expected = (Eigen::VectorXd(5) << 1, 0, 0.25, 0, 0).finished();
    EXPECT_LT((d.imodel.min_poly - expected).cwiseAbs().maxCoeff(), 1e-14);
    EXPECT_EQ(d.K.rows(), 3);
    EXPECT_EQ(d.K.cols(), 18);
    EXPECT_EQ(d.controller_dim(), 18);
  }
}

// The separation principle: Abar_ci(0) has exactly the K-poles and the L-poles.
void expect_nominal_eigenvalues_are_requested_poles(const Scenario& s) {
  const NetworkDesign net = design_network(s);
  for (std::size_t i = 0; i < s.drones.size(); ++i) {
    const DroneCertificate c = certify_drone(s, net.drones[i], i);
    // Distinct poles of moderate spread: eigenvalue condition numbers of order 1e3 at most,
    // so 1e-8 relative leaves a wide margin over the ~1e-13 we observe.
    EXPECT_LT(c.placement_error, 1e-8) << "drone " << s.drones[i].id;
    EXPECT_EQ(c.eigenvalues_nominal.size(), static_cast<std::size_t>(12 + 3 * net.drones[i].imodel.m));
  }
}

TEST(Design, PaperNominalEigenvaluesAreTheRequestedPoles) { expect_nominal_eigenvalues_are_requested_poles(paper_scenario()); }

TEST(Design, SecondScenarioNominalEigenvaluesAreTheRequestedPoles) {
  expect_nominal_eigenvalues_are_requested_poles(test::load_data_scenario("swarm-6.json"));
}

TEST(Design, PaperXAxisGetsEveryThirdPole) {
  const NetworkDesign net = design_network(paper_scenario());
  const auto& x = net.drones[0].controller_poles[0];
  ASSERT_EQ(x.size(), 6u);
  const double expected[] = {-0.5, -0.8, -1.1, -1.4, -1.7, -2.0};
  for (std::size_t k = 0; k < 6; ++k) EXPECT_NEAR(x[k].real(), expected[k], 1e-15);
}

TEST(Design, AxesAreDecoupled) {
  // Each axis's per-axis gains act on its own coordinates only: K(a, b) = 0 across axes.
  const NetworkDesign net = design_network(paper_scenario());
  const auto& d = net.drones[1];
  const int m = d.imodel.m;
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b) {
      if (a == b) continue;
      EXPECT_EQ(d.K(a, b), 0.0);
      EXPECT_EQ(d.K(a, 3 + b), 0.0);
      for (int j = 0; j < m; ++j) EXPECT_EQ(d.K(a, 6 + b * m + j), 0.0);
      EXPECT_EQ(d.L(b, a), 0.0);
      EXPECT_EQ(d.L(3 + b, a), 0.0);
    }
}

TEST(Design, ObserverPolesPlaced) {
  const NetworkDesign net = design_network(paper_scenario());
  const auto& d = net.drones[2];
  const auto eig = sorted_eigenvalues(d.A_nominal - d.L * drone_C());
  const double expected[] = {-1, -2, -2.5, -3, -3.5, -4};
  ASSERT_EQ(eig.size(), 6u);
  for (std::size_t k = 0; k < 6; ++k) EXPECT_NEAR(eig[k].real(), expected[k], 1e-10 * std::abs(expected[k]));
}

TEST(Design, WrongControllerPoleCountNamesTheCountNeeded) {
  Scenario s = paper_scenario();
  s.design.controller_poles.flat.pop_back();
  try {
    design_network(s);
    FAIL() << "expected ScenarioError";
  } catch (const ScenarioError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("design.controller_poles"), std::string::npos) << what;
    EXPECT_NE(what.find("expected 18 poles"), std::string::npos) << what;
    EXPECT_NE(what.find("own \"design\" block"), std::string::npos) << what;
  }
}

TEST(Design, DroneWithoutFormationNeedsItsOwnDesignBlock) {
  Scenario s = paper_scenario();
  s.drones[3].formation = Formation{Eigen::MatrixXd(0, 0), Eigen::MatrixXd(3, 0), Eigen::VectorXd(0)};
  try {
    design_network(s);
    FAIL() << "expected ScenarioError";
  } catch (const ScenarioError& e) {
    const std::string what = e.what();
    // m = 2 for a rigid pursuit of a ramp: 3 (2 + 2) = 12 poles.
    EXPECT_NE(what.find("expected 12 poles"), std::string::npos) << what;
    EXPECT_NE(what.find("(id 4)"), std::string::npos) << what;
  }
}

TEST(Design, AbarDerivativeIsTheAffineSlope) {
  const NetworkDesign net = design_network(paper_scenario());
  const auto& d = net.drones[0];
  const Eigen::MatrixXd slope = Abar_c(d, 1.0, 0.7) - Abar_c(d, 1.0, -0.3);
  // Abar_c is affine in w: the difference over a unit step is exactly E (no rounding:
  // only the -k entries change, by an exactly representable amount).
  EXPECT_EQ(slope, Abar_c_derivative(d));
}

// Issue 10 item 2: k_nominal 1e62 crashed every command; now a DesignError that names the
// drone (path and id), the axis, the pole list and k_nominal.
TEST(Design, HugeDampingIsRefusedNamingDroneAndAxis) {
  Scenario s = paper_scenario();
  s.drones[3].k_nominal = 1e62;
  try {
    design_network(s);
    FAIL() << "expected DesignError";
  } catch (const DesignError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("drones[3] (id 4)"), std::string::npos) << what;
    EXPECT_NE(what.find("axis x"), std::string::npos) << what;
    EXPECT_NE(what.find("design.controller_poles"), std::string::npos) << what;
    EXPECT_NE(what.find("k_nominal = 1e+62"), std::string::npos) << what;
  }
  // An internal model with huge frequencies names the drone too (was "(A, b) is not controllable").
  s = paper_scenario();
  s.drones[2].formation.Phi << 0, 0, -1e10, 0, 0, 0, 1e10, 0, 0;
  try {
    design_network(s);
    FAIL() << "expected DesignError";
  } catch (const DesignError& e) {
    EXPECT_NE(std::string(e.what()).find("drones[2] (id 3)"), std::string::npos) << e.what();
  }
}

// k_nominal 500 used to be "not controllable": each axis now places its poles.
TEST(Design, LargeDampingPlacesEveryAxis) {
  Scenario s = paper_scenario();
  s.drones[3].k_nominal = 500;
  const DroneDesign d = design_drone(s, 3);
  EXPECT_TRUE(d.K.allFinite());
  EXPECT_TRUE(d.L.allFinite());
}

// Per-axis lists whose total is right but whose axes are not (3/1/2): each axis named.
TEST(Design, PerAxisPoleCountsNameEachAxis) {
  Scenario s = paper_scenario();
  PoleSpec spec;
  spec.per_axis = true;
  spec.axes[0] = {-1.0, -2.0, -2.5};
  spec.axes[1] = {-3.0};
  spec.axes[2] = {-3.5, -4.0};
  s.design.observer_poles = spec;
  try {
    design_network(s);
    FAIL() << "expected ScenarioError";
  } catch (const ScenarioError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("expected 2 poles on each axis"), std::string::npos) << what;
    EXPECT_NE(what.find("x: 3 (too many), y: 1 (too few), z: 2"), std::string::npos) << what;
  }
}

}  // namespace
}  // namespace formpursuit
