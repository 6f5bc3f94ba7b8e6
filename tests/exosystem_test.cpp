#include "formpursuit/model/exosystem.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

namespace formpursuit {
namespace {

Formation paper_formation() {
  Formation f;
  f.Phi = Eigen::MatrixXd(3, 3);
  f.Phi << 0, 0, -0.5, 0, 0, 0, 0.5, 0, 0;
  f.phi = Eigen::MatrixXd::Identity(3, 3);
  f.h0 = Eigen::Vector3d(0, 0, 100);
  return f;
}

TEST(ShiftMatrix, IsJnPlus1WithOnesExactlyOnTheFirstSuperdiagonal) {
  for (int n = 0; n <= 5; ++n) {
    const Eigen::MatrixXd J = shift_matrix(n);
    ASSERT_EQ(J.rows(), n + 1);
    ASSERT_EQ(J.cols(), n + 1);
    for (int i = 0; i <= n; ++i) {
      for (int j = 0; j <= n; ++j) EXPECT_EQ(J(i, j), j == i + 1 ? 1.0 : 0.0) << n << ": " << i << "," << j;
    }
  }
}

TEST(TargetUps, IsTheDerivativeMajorShiftKronI3) {
  for (int order = 0; order <= 4; ++order) {
    const Eigen::MatrixXd Ups = target_Ups(order);
    const int d = 3 * (order + 1);
    ASSERT_EQ(Ups.rows(), d);
    ASSERT_EQ(Ups.cols(), d);
    // Ups(3k + a, 3(k+1) + a) = 1: derivative k of axis a is driven by derivative k+1 of axis a.
    Eigen::MatrixXd expected = Eigen::MatrixXd::Zero(d, d);
    for (int k = 0; k < order; ++k) {
      for (int a = 0; a < 3; ++a) expected(3 * k + a, 3 * (k + 1) + a) = 1.0;
    }
    EXPECT_EQ(Ups, expected) << "order " << order;
  }
}

TEST(TargetUps, IsNilpotentOfIndexOrderPlusOne) {
  for (int order = 0; order <= 4; ++order) {
    const Eigen::MatrixXd Ups = target_Ups(order);
    Eigen::MatrixXd P = Eigen::MatrixXd::Identity(Ups.rows(), Ups.cols());
    for (int k = 0; k < order; ++k) P = P * Ups;
    EXPECT_GT(P.norm(), 0.5) << "Ups^n must not vanish, order " << order;  // exact 0/1 entries
    EXPECT_EQ((P * Ups).norm(), 0.0) << "Ups^{n+1} must vanish, order " << order;
  }
}

TEST(TargetPi, SelectsThePositionBlock) {
  const Eigen::MatrixXd Pi = target_Pi(2);
  ASSERT_EQ(Pi.rows(), 3);
  ASSERT_EQ(Pi.cols(), 9);
  Eigen::MatrixXd expected = Eigen::MatrixXd::Zero(3, 9);
  expected.leftCols(3).setIdentity();
  EXPECT_EQ(Pi, expected);
}

TEST(VirtualLeader, StacksTheFormationGeneratorAboveTheTarget) {
  const Formation f = paper_formation();
  const VirtualLeader leader = virtual_leader(f, 1);
  ASSERT_EQ(leader.Ups_i.rows(), 9);
  ASSERT_EQ(leader.Pi_i.cols(), 9);
  EXPECT_EQ(leader.Ups_i.topLeftCorner(3, 3), f.Phi);
  EXPECT_EQ(leader.Ups_i.bottomRightCorner(6, 6), target_Ups(1));
  EXPECT_EQ(leader.Ups_i.topRightCorner(3, 6).norm(), 0.0);
  EXPECT_EQ(leader.Ups_i.bottomLeftCorner(6, 3).norm(), 0.0);
  EXPECT_EQ(leader.Pi_i.leftCols(3), f.phi);
  EXPECT_EQ(leader.Pi_i.rightCols(6), target_Pi(1));
}

TEST(VirtualLeader, OfAnEmptyFormationIsTheTargetItself) {
  Formation empty;  // Phi 0 x 0, phi 0 x 0 as default-constructed
  VirtualLeader leader = virtual_leader(empty, 2);
  EXPECT_EQ(leader.Ups_i, target_Ups(2));
  EXPECT_EQ(leader.Pi_i, target_Pi(2));
  empty.phi = Eigen::MatrixXd(3, 0);  // the scenario loader's shape
  leader = virtual_leader(empty, 2);
  EXPECT_EQ(leader.Pi_i, target_Pi(2));
}

TEST(VirtualLeader, RejectsMismatchedFormationShapes) {
  Formation f = paper_formation();
  f.phi = Eigen::MatrixXd::Identity(3, 2);
  EXPECT_THROW(virtual_leader(f, 1), std::invalid_argument);
}

// r0(t) = a0 + a1 t + a2 t^2 + a3 t^3 per axis; v0 holds (r0, r0', r0'', r0''') derivative-major.
// Entries are O(1e3); the Taylor sum adds four terms, so 1e-12 relative is rounding level.
TEST(TargetState, ReproducesTheCubicAndItsDerivativesExactly) {
  const Eigen::Vector3d a0(1, -2, 3), a1(0.5, 4, -1), a2(-0.25, 0.1, 2), a3(0.02, -0.3, 0.7);
  Target target;
  target.order = 3;
  target.state0.resize(12);
  target.state0 << a0, a1, 2 * a2, 6 * a3;
  for (double t : {0.0, 0.7, 3.0, 12.5}) {
    Eigen::VectorXd expected(12);
    expected << a0 + a1 * t + a2 * t * t + a3 * t * t * t, a1 + 2 * a2 * t + 3 * a3 * t * t, 2 * a2 + 6 * a3 * t,
        6 * a3;
    const Eigen::VectorXd v = target_state(target, t);
    EXPECT_LE((v - expected).norm(), 1e-12 * expected.norm()) << "t = " << t;
  }
}

TEST(TargetState, OfThePaperScenarioIsTheStraightLine) {
  Target target;
  target.order = 1;
  target.state0.resize(6);
  target.state0 << 100, 0, 300, 0, 10, 0;
  const Eigen::VectorXd v = target_state(target, 7.5);
  EXPECT_EQ(target_Pi(1) * v, Eigen::Vector3d(100, 75, 300));  // exact in binary
}

TEST(TargetState, IsAFlow) {
  // v(t + s) = state at s started from v(t): the semigroup property of expm(Ups t).
  Target target;
  target.order = 2;
  target.state0.resize(9);
  target.state0 << 1, 2, 3, -1, 0.5, 0.25, 0.1, -0.2, 0.3;
  Target later = target;
  later.state0 = target_state(target, 2.0);
  const Eigen::VectorXd direct = target_state(target, 5.0);
  EXPECT_LE((target_state(later, 3.0) - direct).norm(), 1e-13 * direct.norm());
}

TEST(TargetState, RejectsAStateOfTheWrongSize) {
  Target target;
  target.order = 1;
  target.state0 = Eigen::VectorXd::Zero(3);
  EXPECT_THROW(target_state(target, 1.0), std::invalid_argument);
  EXPECT_THROW(target_Ups(-1), std::invalid_argument);
}

}  // namespace
}  // namespace formpursuit
