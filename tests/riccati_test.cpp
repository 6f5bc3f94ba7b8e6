#include "formpursuit/design/riccati.hpp"

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <stdexcept>

#include "formpursuit/core/errors.hpp"
#include "formpursuit/model/exosystem.hpp"

namespace formpursuit {
namespace {

/// The per-axis theta: entry (i, j) is block (i, j) of Theta, whose x-x entry is Theta(3i, 3j).
Eigen::MatrixXd per_axis(const Eigen::MatrixXd& Theta) {
  const Eigen::Index n1 = Theta.rows() / 3;
  Eigen::MatrixXd theta(n1, n1);
  for (Eigen::Index i = 0; i < n1; ++i) {
    for (Eigen::Index j = 0; j < n1; ++j) theta(i, j) = Theta(3 * i, 3 * j);
  }
  return theta;
}

double dense_spectral_abscissa(const Eigen::MatrixXd& M) {
  return Eigen::EigenSolver<Eigen::MatrixXd>(M, false).eigenvalues().real().maxCoeff();
}

// Closed forms of model.md section 2. The Schur method is backward stable and these problems are
// well conditioned (cond(theta) < 10), so 1e-12 leaves a margin of ~100 over rounding.
TEST(TargetRiccati, OrderZeroIsOne) {
  const RiccatiSolution sol = solve_target_riccati(0);
  EXPECT_NEAR((sol.Theta - Eigen::Matrix3d::Identity()).norm(), 0.0, 1e-12);
  EXPECT_NEAR((sol.F - Eigen::Matrix3d::Identity()).norm(), 0.0, 1e-12);
}

TEST(TargetRiccati, OrderOneMatchesTheClosedForm) {
  Eigen::Matrix2d expected;
  expected << std::sqrt(3.0), 1, 1, std::sqrt(3.0);
  EXPECT_NEAR((per_axis(solve_target_riccati(1).Theta) - expected).norm(), 0.0, 1e-12);
}

TEST(TargetRiccati, OrderTwoMatchesTheClosedForm) {
  const double s = std::sqrt(2.0);
  Eigen::Matrix3d expected;
  expected << 1 + s, 1 + s, 1, 1 + s, 2 * (1 + s), 1 + s, 1, 1 + s, 1 + s;
  EXPECT_NEAR((per_axis(solve_target_riccati(2).Theta) - expected).norm(), 0.0, 1e-12);
}

// ||Theta||_F grows like 3^n (315 at n = 5), so the quadratic term is ~1e5 and merely evaluating
// the residual has a rounding floor of eps ||Theta||_F^2 ~ 2e-11 at n = 5 (observed: 2.3e-11 there,
// <= 6e-13 for n <= 4). 1e-10 absolute is ~4x that floor at the largest order tested.
TEST(TargetRiccati, SolutionsForOrdersZeroToFiveHaveTinyResidualAndArePositiveDefinite) {
  for (int n = 0; n <= 5; ++n) {
    const RiccatiSolution sol = solve_target_riccati(n);
    EXPECT_LT(sol.residual, 1e-10) << "order " << n;
    EXPECT_GT(sol.min_eigenvalue, 0.0) << "order " << n;
    const double min_eig =
        Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(sol.Theta, Eigen::EigenvaluesOnly).eigenvalues().minCoeff();
    EXPECT_NEAR(sol.min_eigenvalue, min_eig, 1e-14) << "order " << n;
    EXPECT_EQ((sol.Theta - sol.Theta.transpose()).norm(), 0.0) << "symmetrised exactly, order " << n;
  }
}

TEST(TargetRiccati, FullThetaIsThetaKronI3AndSolvesTheFullAre) {
  for (int n = 0; n <= 3; ++n) {
    const RiccatiSolution sol = solve_target_riccati(n);
    const Eigen::MatrixXd theta = per_axis(sol.Theta);
    for (int i = 0; i <= n; ++i) {
      for (int j = 0; j <= n; ++j) {
        EXPECT_EQ(sol.Theta.block(3 * i, 3 * j, 3, 3), theta(i, j) * Eigen::Matrix3d::Identity()) << n;
      }
    }
    const Eigen::MatrixXd Ups = target_Ups(n);
    const Eigen::MatrixXd Pi = target_Pi(n);
    const Eigen::MatrixXd R = sol.Theta * Ups.transpose() + Ups * sol.Theta -
                              sol.Theta * Pi.transpose() * Pi * sol.Theta +
                              Eigen::MatrixXd::Identity(Ups.rows(), Ups.cols());
    EXPECT_LT(R.norm(), 1e-10) << "order " << n;  // same bound as above
    EXPECT_NEAR(R.norm(), sol.residual, 1e-12) << "reported residual, order " << n;
    EXPECT_EQ(sol.F, sol.Theta * Pi.transpose());
    EXPECT_EQ(sol.F.rows(), 3 * (n + 1));
    EXPECT_EQ(sol.F.cols(), 3);
  }
}

// The stabilising property: J - f pi (per axis) and Ups - F Pi (full) are Hurwitz. Their
// spectral abscissa is -sin(pi / (n + 2)) (observed), -0.43 at n = 5: -0.1 is far from the boundary.
TEST(TargetRiccati, EstimatorErrorMatrixIsHurwitz) {
  for (int n = 0; n <= 5; ++n) {
    const RiccatiSolution sol = solve_target_riccati(n);
    const Eigen::MatrixXd theta = per_axis(sol.Theta);
    const Eigen::MatrixXd pi = Eigen::MatrixXd::Identity(1, n + 1);
    const Eigen::MatrixXd f = theta * pi.transpose();
    EXPECT_LT(dense_spectral_abscissa(shift_matrix(n) - f * pi), -0.1) << "order " << n;
    EXPECT_LT(dense_spectral_abscissa(target_Ups(n) - sol.F * target_Pi(n)), -0.1) << "order " << n;
  }
}

// A general LQR-type CARE (4 states, 2 inputs, unstable open loop). Entries O(1): a residual of
// 1e-11 is ~1e5 eps, a generous bound for a backward-stable method on a well-conditioned problem.
TEST(SolveCare, SolvesAnLqrProblemToRoundingLevelAndStabilises) {
  Eigen::Matrix4d A;
  A << 0.3, 1.0, -0.2, 0.0,
       -1.1, 0.5, 0.7, 0.4,
       0.2, -0.6, 0.1, 1.3,
       0.9, 0.0, -0.8, -0.4;
  Eigen::Matrix<double, 4, 2> B;
  B << 1.0, 0.0, 0.5, -0.3, 0.0, 1.2, -0.7, 0.4;
  Eigen::Matrix<double, 2, 4> Cq;
  Cq << 1.0, -0.5, 0.0, 0.3, 0.0, 0.8, 1.0, -0.2;
  const Eigen::Matrix4d Q = Cq.transpose() * Cq + 0.1 * Eigen::Matrix4d::Identity();
  ASSERT_GT(dense_spectral_abscissa(A), 0.0) << "the test wants an unstable open loop";
  const Eigen::MatrixXd X = solve_care(A, B, Q);
  EXPECT_LT(care_residual(A, B, Q, X), 1e-11);
  EXPECT_EQ((X - X.transpose()).norm(), 0.0);
  EXPECT_GT(Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(X).eigenvalues().minCoeff(), 0.0);
  EXPECT_LT(dense_spectral_abscissa(A - B * B.transpose() * X), 0.0);
}

TEST(SolveCare, ThrowsWhenTheHamiltonianHasEigenvaluesOnTheImaginaryAxis) {
  // A = 0, B = 0, Q = 1: H = [[0, 0], [-1, 0]] has the double eigenvalue 0.
  try {
    solve_care(Eigen::MatrixXd::Zero(1, 1), Eigen::MatrixXd::Zero(1, 1), Eigen::MatrixXd::Ones(1, 1));
    FAIL() << "expected DesignError";
  } catch (const DesignError& e) {
    EXPECT_NE(std::string(e.what()).find("imaginary axis"), std::string::npos) << e.what();
  }
}

TEST(SolveCare, ThrowsWhenAnUnstableModeIsNotStabilisable) {
  // A = 1, B = 0, Q = 1: H has eigenvalues +-1 (split fine) but the stable eigenvector is (0, 1),
  // so U11 = 0: there is no stabilising solution.
  EXPECT_THROW(solve_care(Eigen::MatrixXd::Ones(1, 1), Eigen::MatrixXd::Zero(1, 1), Eigen::MatrixXd::Ones(1, 1)),
               DesignError);
}

TEST(SolveCare, RejectsMismatchedDimensions) {
  EXPECT_THROW(solve_care(Eigen::MatrixXd::Zero(2, 2), Eigen::MatrixXd::Zero(3, 1), Eigen::MatrixXd::Zero(2, 2)),
               std::invalid_argument);
}

}  // namespace
}  // namespace formpursuit
