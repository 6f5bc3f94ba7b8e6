#include "formpursuit/design/internal_model.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <stdexcept>

#include "formpursuit/core/errors.hpp"
#include "formpursuit/model/exosystem.hpp"

namespace formpursuit {
namespace {

Eigen::MatrixXd paper_phi() {
  Eigen::MatrixXd Phi(3, 3);
  Phi << 0, 0, -0.5, 0, 0, 0, 0.5, 0, 0;
  return Phi;
}

Eigen::Matrix2d rotation_generator(double w) {
  Eigen::Matrix2d R;
  R << 0, -w, w, 0;
  return R;
}

Eigen::MatrixXd block_diag(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  Eigen::MatrixXd out = Eigen::MatrixXd::Zero(a.rows() + b.rows(), a.cols() + b.cols());
  out.topLeftCorner(a.rows(), a.cols()) = a;
  out.bottomRightCorner(b.rows(), b.cols()) = b;
  return out;
}

/// A fixed well-conditioned similarity (cond ~ 10), so that computed eigenvalues are perturbed
/// the way a user's non-triangular Phi perturbs them.
Eigen::MatrixXd similar(const Eigen::MatrixXd& M) {
  const Eigen::Index n = M.rows();
  Eigen::MatrixXd T = Eigen::MatrixXd::Identity(n, n);
  for (Eigen::Index i = 0; i < n; ++i) {
    for (Eigen::Index j = 0; j < n; ++j) T(i, j) += 0.3 * std::sin(1.7 * i + 2.3 * j + 0.5);
  }
  return T * M * T.inverse();
}

/// Coefficients of q1 * q2 (highest power first).
Eigen::VectorXd multiply(const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
  Eigen::VectorXd out = Eigen::VectorXd::Zero(a.size() + b.size() - 1);
  for (Eigen::Index i = 0; i < a.size(); ++i) out.segment(i, b.size()) += a(i) * b;
  return out;
}

/// l^k.
Eigen::VectorXd monomial(int k) { return Eigen::VectorXd::Unit(k + 1, 0); }

Eigen::MatrixXd ups_i(const Eigen::MatrixXd& Phi, int order) {
  Formation f;
  f.Phi = Phi;
  f.phi = Eigen::MatrixXd::Zero(3, Phi.rows());
  return virtual_leader(f, order).Ups_i;
}

/// Checks q against `expected` and that q(Ups_i) vanishes. Coefficients here are O(1) sums of
/// products of O(1) eigenvalues, so 1e-12 (absolute) is a few hundred eps; for the exactly
/// representable paper case the brief's 1e-14 is used separately.
void expect_internal_model(const Eigen::MatrixXd& Phi, int order, const Eigen::VectorXd& expected) {
  const InternalModel im = internal_model(Phi, order);
  ASSERT_EQ(im.min_poly.size(), expected.size()) << "q = " << im.min_poly.transpose();
  EXPECT_LE((im.min_poly - expected).cwiseAbs().maxCoeff(), 1e-12) << "q = " << im.min_poly.transpose();
  EXPECT_EQ(im.m, expected.size() - 1);
  EXPECT_LE(evaluate_polynomial(im.min_poly, ups_i(Phi, order)).norm(), 1e-12);
  EXPECT_LE(im.verification, 1e-12);
}

TEST(InternalModel, OfThePaperFormationIsL4PlusQuarterL2) {
  const InternalModel im = internal_model(paper_phi(), 1);
  ASSERT_EQ(im.m, 4);
  Eigen::VectorXd expected(5);
  expected << 1, 0, 0.25, 0, 0;
  EXPECT_LE((im.min_poly - expected).cwiseAbs().maxCoeff(), 1e-14) << im.min_poly.transpose();
}

TEST(InternalModel, OfAnEmptyFormationIsLToTheOrderPlusOne) {
  for (int n = 0; n <= 4; ++n) expect_internal_model(Eigen::MatrixXd(0, 0), n, monomial(n + 1));
}

TEST(InternalModel, JordanBlockAtZeroTakesTheLargerIndex) {
  Eigen::MatrixXd J(2, 2);
  J << 0, 1, 0, 0;
  expect_internal_model(J, 0, monomial(2));  // index 2 in Phi beats n + 1 = 1
  expect_internal_model(J, 3, monomial(4));  // n + 1 = 4 beats 2
}

TEST(InternalModel, RepeatedDiagonalisableEigenvalueAppearsOnce) {
  Eigen::VectorXd l_minus_1(2);
  l_minus_1 << 1, -1;
  expect_internal_model(Eigen::MatrixXd::Identity(2, 2), 1, multiply(l_minus_1, monomial(2)));
  expect_internal_model(similar(Eigen::MatrixXd::Identity(2, 2)), 1, multiply(l_minus_1, monomial(2)));
}

TEST(InternalModel, JordanBlockAtHalfGivesTheSquaredFactor) {
  Eigen::MatrixXd J(2, 2);
  J << 0.5, 1, 0, 0.5;
  Eigen::VectorXd squared(3);  // (l - 0.5)^2
  squared << 1, -1, 0.25;
  expect_internal_model(J, 0, multiply(squared, monomial(1)));
  expect_internal_model(similar(J), 0, multiply(squared, monomial(1)));
  const std::vector<EigenvalueIndex> idx = eigenvalue_indices(similar(J));
  ASSERT_EQ(idx.size(), 1u);
  EXPECT_NEAR(std::abs(idx[0].value - 0.5), 0.0, 1e-12);  // the cluster mean is well-conditioned
  EXPECT_EQ(idx[0].index, 2);
  EXPECT_EQ(idx[0].algebraic_multiplicity, 2);
}

TEST(InternalModel, RepeatedDiagonalisableRotationAppearsOnce) {
  const double w = 0.7;
  const Eigen::MatrixXd Phi = block_diag(rotation_generator(w), rotation_generator(w));
  Eigen::VectorXd quadratic(3);  // l^2 + w^2
  quadratic << 1, 0, w * w;
  expect_internal_model(Phi, 1, multiply(quadratic, monomial(2)));
  expect_internal_model(similar(Phi), 1, multiply(quadratic, monomial(2)));
  const std::vector<EigenvalueIndex> idx = eigenvalue_indices(Phi);
  ASSERT_EQ(idx.size(), 2u);
  EXPECT_EQ(idx[0].index, 1);
  EXPECT_EQ(idx[0].algebraic_multiplicity, 2);
  EXPECT_EQ(idx[0].value, std::conj(idx[1].value));
  EXPECT_GT(idx[0].value.imag(), 0.0);
}

TEST(InternalModel, NonDiagonalisableComplexPairGivesTheSquaredQuadratic) {
  const double w = 0.7;
  Eigen::MatrixXd Phi = Eigen::MatrixXd::Zero(4, 4);
  Phi.topLeftCorner(2, 2) = rotation_generator(w);
  Phi.bottomRightCorner(2, 2) = rotation_generator(w);
  Phi.topRightCorner(2, 2).setIdentity();
  Eigen::VectorXd quadratic(3);
  quadratic << 1, 0, w * w;
  const Eigen::VectorXd expected = multiply(multiply(quadratic, quadratic), monomial(2));
  expect_internal_model(Phi, 1, expected);
  expect_internal_model(similar(Phi), 1, expected);
}

// The computed eigenvalues of a similarity-transformed 3 x 3 Jordan block scatter by ~eps^{1/3}
// ~ 1e-5; clustering plus ranks still finds one eigenvalue of index 3.
TEST(InternalModel, ScatteredEigenvaluesOfATransformedJordanBlockAreOneEigenvalue) {
  const Eigen::MatrixXd J3 = shift_matrix(2);  // J_3
  const std::vector<EigenvalueIndex> idx = eigenvalue_indices(similar(J3));
  ASSERT_EQ(idx.size(), 1u);
  EXPECT_EQ(idx[0].index, 3);
  EXPECT_EQ(idx[0].algebraic_multiplicity, 3);
  expect_internal_model(similar(J3), 0, monomial(3));
  expect_internal_model(similar(J3), 4, monomial(5));
}

// Close but distinct eigenvalues must not be merged: powers (M - l I)^k would shrink the
// singular value 1e-5 to 1e-10 and call it zero; the staircase keeps it at 1e-5.
TEST(EigenvalueIndices, CloseDistinctEigenvaluesStaySeparate) {
  Eigen::MatrixXd M = Eigen::MatrixXd::Zero(2, 2);
  M(1, 1) = 1e-5;
  const std::vector<EigenvalueIndex> diag = eigenvalue_indices(M);
  ASSERT_EQ(diag.size(), 2u);
  EXPECT_EQ(diag[0].index, 1);
  EXPECT_EQ(diag[1].index, 1);
  M(0, 1) = 1.0;  // non-normal: within ~1e-9 of a Jordan block, yet distinct
  M(1, 1) = 5e-5;
  const std::vector<EigenvalueIndex> nonnormal = eigenvalue_indices(M);
  ASSERT_EQ(nonnormal.size(), 2u);
  EXPECT_EQ(nonnormal[0].index, 1);
  EXPECT_EQ(nonnormal[1].index, 1);
}

// Random Phi = T blockdiag(...) T^{-1} built from zero Jordan blocks (sizes 1-3), rotations and
// defective rotation pairs (2 x 2 Jordan blocks of a complex pair), with T = I + uniform noise
// in [-0.5, 0.5) (cond(T) up to 2.5e3 over these cases). The degree m of q is known from the blocks; every decision must
// match it. (mt19937's raw output is fixed by the standard, so the cases are portable.)
TEST(InternalModel, DecidesTheDegreeUnderRandomSimilarities) {
  std::mt19937 rng(20240455);
  auto uniform = [&rng]() { return static_cast<double>(rng()) / 4294967296.0 - 0.5; };
  for (int trial = 0; trial < 300; ++trial) {
    std::vector<Eigen::MatrixXd> blocks;
    int zero_index = 0;
    int rotation_index[2] = {0, 0};
    for (int b = 0; b < 1 + trial % 3; ++b) {
      const int kind = static_cast<int>(rng() % 5);
      if (kind <= 2) {  // zero Jordan block of size kind + 1
        blocks.push_back(shift_matrix(kind));  // J_{kind+1}
        zero_index = std::max(zero_index, kind + 1);
      } else {
        const int r = kind - 3;  // frequency 0.4 or 0.8
        const Eigen::Matrix2d R = rotation_generator(0.4 * (r + 1));
        if (trial % 2 == 0) {
          blocks.push_back(R);
          rotation_index[r] = std::max(rotation_index[r], 1);
        } else {
          Eigen::MatrixXd B = block_diag(R, R);
          B.topRightCorner(2, 2).setIdentity();
          blocks.push_back(B);
          rotation_index[r] = 2;
        }
      }
    }
    Eigen::MatrixXd M(0, 0);
    for (const Eigen::MatrixXd& b : blocks) M = block_diag(M, b);
    Eigen::MatrixXd T = Eigen::MatrixXd::Identity(M.rows(), M.cols());
    for (Eigen::Index i = 0; i < T.rows(); ++i) {
      for (Eigen::Index j = 0; j < T.cols(); ++j) T(i, j) += uniform();
    }
    const int order = trial % 3;
    const int expected_m = 2 * (rotation_index[0] + rotation_index[1]) + std::max(zero_index, order + 1);
    const InternalModel im = internal_model(T * M * T.inverse(), order);
    EXPECT_EQ(im.m, expected_m) << "trial " << trial << ": q = " << im.min_poly.transpose();
  }
}

TEST(InternalModel, CompanionRealisationHasTheRightShapesAndAnnihilatesItself) {
  const InternalModel im = internal_model(paper_phi(), 1);
  const int m = im.m;
  ASSERT_EQ(im.g1.rows(), m);
  ASSERT_EQ(im.g1.cols(), m);
  ASSERT_EQ(im.g2.size(), m);
  ASSERT_EQ(im.G1.rows(), 3 * m);
  ASSERT_EQ(im.G1.cols(), 3 * m);
  ASSERT_EQ(im.G2.rows(), 3 * m);
  ASSERT_EQ(im.G2.cols(), 3);
  for (int i = 0; i + 1 < m; ++i) EXPECT_EQ(im.g1(i, i + 1), 1.0);
  for (int j = 0; j < m; ++j) EXPECT_EQ(im.g1(m - 1, j), -im.min_poly(m - j));
  EXPECT_EQ(im.g2, Eigen::VectorXd::Unit(m, m - 1));
  // Cayley-Hamilton for the companion matrix: its characteristic polynomial is q. The entries
  // are 0, 1 and 0.25, so the evaluation is exact.
  EXPECT_EQ(evaluate_polynomial(im.min_poly, im.g1).norm(), 0.0);
  for (int a = 0; a < 3; ++a) {
    EXPECT_EQ(im.G1.block(a * m, a * m, m, m), im.g1);
    EXPECT_EQ(im.G2.block(a * m, 0, m, 3).col(a), im.g2);
  }
  EXPECT_EQ(im.G1.norm() * im.G1.norm(), 3 * im.g1.squaredNorm());  // nothing off the diagonal blocks
  EXPECT_EQ(im.G2.sum(), 3.0);
}

TEST(InternalModel, RejectsAFormationWithADecayingMode) {
  Eigen::MatrixXd Phi = rotation_generator(1.0);
  Phi.diagonal().setConstant(-0.1);
  try {
    internal_model(Phi, 1);
    FAIL() << "expected DesignError";
  } catch (const DesignError& e) {
    EXPECT_NE(std::string(e.what()).find("Re >= 0"), std::string::npos) << e.what();
  }
  EXPECT_THROW(internal_model(-Eigen::MatrixXd::Identity(1, 1), 0), DesignError);
}

TEST(InternalModel, AcceptsAnExpandingMode) {
  Eigen::VectorXd l_minus_2(2);
  l_minus_2 << 1, -2;
  expect_internal_model(2.0 * Eigen::MatrixXd::Identity(1, 1), 0, multiply(l_minus_2, monomial(1)));
}

TEST(PolynomialFromRoots, RequiresConjugateClosure) {
  EXPECT_THROW(polynomial_from_roots({{{0.0, 1.0}, 1, 1}}), std::invalid_argument);
  const Eigen::VectorXd q = polynomial_from_roots({{{0.0, 2.0}, 1, 1}, {{0.0, -2.0}, 1, 1}, {{-1.0, 0.0}, 2, 2}});
  Eigen::VectorXd expected(5);  // (l^2 + 4)(l + 1)^2 = l^4 + 2 l^3 + 5 l^2 + 8 l + 4
  expected << 1, 2, 5, 8, 4;
  EXPECT_LE((q - expected).cwiseAbs().maxCoeff(), 1e-14);
}

TEST(EvaluatePolynomial, IsHorner) {
  Eigen::VectorXd q(3);  // l^2 - 3 l + 2 = (l - 1)(l - 2)
  q << 1, -3, 2;
  EXPECT_EQ(evaluate_polynomial(q, Eigen::Vector2d(1, 2).asDiagonal().toDenseMatrix()).norm(), 0.0);
  EXPECT_EQ(evaluate_polynomial(q, 3.0 * Eigen::MatrixXd::Identity(1, 1))(0, 0), 2.0);
}

}  // namespace
}  // namespace formpursuit
