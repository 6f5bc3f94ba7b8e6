#include "formpursuit/design/pole_placement.hpp"

#include <gtest/gtest.h>

#include <limits>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "formpursuit/core/errors.hpp"

namespace formpursuit {
namespace {

using Complex = std::complex<double>;

PoleSpec flat(const PoleList& poles) {
  PoleSpec spec;
  spec.flat = poles;
  return spec;
}

PoleList reals(std::initializer_list<double> values) {
  PoleList out;
  for (double v : values) out.emplace_back(v, 0.0);
  return out;
}

/// The paper's controller poles -0.5, -0.6, ..., -2.2 (18).
PoleList paper_controller_poles() {
  PoleList out;
  for (int k = 0; k < 18; ++k) out.emplace_back(-0.5 - 0.1 * k, 0.0);
  return out;
}

void expect_poles(const PoleList& actual, const PoleList& expected, const char* axis) {
  ASSERT_EQ(actual.size(), expected.size()) << axis;
  for (std::size_t k = 0; k < expected.size(); ++k) {
    EXPECT_NEAR(std::abs(actual[k] - expected[k]), 0.0, 1e-15) << axis << "[" << k << "]";
  }
}

/// Faddeev-LeVerrier: characteristic polynomial coefficients, highest power first. Adequate
/// for n <= 8 with O(1) entries (the recursion loses ~log10(n!) digits at worst).
Eigen::VectorXd charpoly(const Eigen::MatrixXd& A) {
  const Eigen::Index n = A.rows();
  Eigen::VectorXd c = Eigen::VectorXd::Zero(n + 1);
  c(0) = 1.0;
  Eigen::MatrixXd M = Eigen::MatrixXd::Zero(n, n);
  for (Eigen::Index k = 1; k <= n; ++k) {
    M = A * M + c(k - 1) * Eigen::MatrixXd::Identity(n, n);
    c(k) = -(A * M).trace() / static_cast<double>(k);
  }
  return c;
}

/// The per-axis augmented plant of model.md section 5: [[a_o, 0], [g2 c, g1]], b = e_2, with
/// k = 1 and g1 the companion of l^4 + 0.25 l^2 (the paper's internal model).
struct Augmented {
  Eigen::MatrixXd A;
  Eigen::VectorXd b;
};

Augmented paper_augmented(double k) {
  Augmented sys;
  sys.A = Eigen::MatrixXd::Zero(6, 6);
  sys.A(0, 1) = 1.0;
  sys.A(1, 1) = -k;
  sys.A(5, 0) = 1.0;  // g2 c: the last internal-model state integrates the position
  sys.A(2, 3) = sys.A(3, 4) = sys.A(4, 5) = 1.0;
  sys.A(5, 4) = -0.25;  // last row of g1: [-alpha_4, -alpha_3, -alpha_2, -alpha_1] = [0, 0, -0.25, 0]
  sys.b = Eigen::VectorXd::Unit(6, 1);
  return sys;
}

/// Sorted eigenvalues for comparison.
PoleList sorted_poles(const Eigen::MatrixXd& M) {
  const Eigen::VectorXcd e = Eigen::EigenSolver<Eigen::MatrixXd>(M, false).eigenvalues();
  PoleList out(e.data(), e.data() + e.size());
  std::sort(out.begin(), out.end(), [](Complex a, Complex b) {
    return a.real() != b.real() ? a.real() < b.real() : a.imag() < b.imag();
  });
  return out;
}

TEST(DealPoles, PaperControllerPolesGoRoundRobinBySpeed) {
  const auto axes = deal_poles(flat(paper_controller_poles()), 6, "design.controller_poles");
  expect_poles(axes[0], reals({-0.5, -0.8, -1.1, -1.4, -1.7, -2.0}), "x");
  expect_poles(axes[1], reals({-0.6, -0.9, -1.2, -1.5, -1.8, -2.1}), "y");
  expect_poles(axes[2], reals({-0.7, -1.0, -1.3, -1.6, -1.9, -2.2}), "z");
}

TEST(DealPoles, PaperObserverPolesAreSortedBeforeDealing) {
  const auto axes = deal_poles(flat(reals({-4, -1, -3.5, -2, -3, -2.5})), 2, "design.observer_poles");
  expect_poles(axes[0], reals({-1, -3}), "x");
  expect_poles(axes[1], reals({-2, -3.5}), "y");
  expect_poles(axes[2], reals({-2.5, -4}), "z");
}

TEST(DealPoles, ConjugatePairSkipsAnAxisWithOneFreeSlot) {
  // Sorted: (-1 +- i) -> x, -2 -> y, -3 -> z, then (-4 +- i) meets x with one free slot and goes to
  // y; -5 -> z, -6 -> x, and -7 finds y full and goes to z.
  const PoleList poles{{-4, -1}, {-2, 0}, {-1, -1}, {-6, 0}, {-1, 1}, {-3, 0}, {-4, 1}, {-7, 0}, {-5, 0}};
  const auto axes = deal_poles(flat(poles), 3, "p");
  expect_poles(axes[0], {{-1, 1}, {-1, -1}, {-6, 0}}, "x");
  expect_poles(axes[1], {{-2, 0}, {-4, 1}, {-4, -1}}, "y");
  expect_poles(axes[2], {{-3, 0}, {-5, 0}, {-7, 0}}, "z");
}

TEST(DealPoles, AConjugatePairThatFitsNowhereIsAnError) {
  const PoleList poles{{-1, 0}, {-2, 0}, {-3, 0}, {-4, 1}, {-4, -1}, {-5, 0}};
  EXPECT_THROW(deal_poles(flat(poles), 2, "p"), ScenarioError);
}

TEST(DealPoles, WrongLengthNamesTheExpectedCount) {
  try {
    deal_poles(flat(reals({-1, -2, -3, -4, -5})), 2, "design.observer_poles");
    FAIL() << "expected ScenarioError";
  } catch (const ScenarioError& e) {
    EXPECT_EQ(e.path(), "design.observer_poles");
    EXPECT_NE(std::string(e.what()).find("expected 6 poles"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("got 5"), std::string::npos) << e.what();
  }
}

TEST(DealPoles, RejectsUnstablePolesAndMissingConjugates) {
  try {
    deal_poles(flat(reals({-1, 0, -2})), 1, "p");
    FAIL() << "expected ScenarioError";
  } catch (const ScenarioError& e) {
    EXPECT_EQ(e.path(), "p[1]");
  }
  EXPECT_THROW(deal_poles(flat({{-1, 1}, {-1, 2}, {-3, 0}, {-4, 0}, {-5, 0}, {-6, 0}}), 2, "p"), ScenarioError);
}

TEST(DealPoles, PerAxisSpecIsCheckedAndReturnedAsGiven) {
  PoleSpec spec;
  spec.per_axis = true;
  spec.axes = {PoleList{{-1, 2}, {-1, -2}}, reals({-3, -1}), reals({-5, -6})};
  const auto axes = deal_poles(spec, 2, "design.observer_poles");
  expect_poles(axes[0], spec.axes[0], "x");
  expect_poles(axes[1], spec.axes[1], "y");
  expect_poles(axes[2], spec.axes[2], "z");
  spec.axes[1] = reals({-3});
  try {
    deal_poles(spec, 2, "design.observer_poles");
    FAIL() << "expected ScenarioError";
  } catch (const ScenarioError& e) {
    EXPECT_EQ(e.path(), "design.observer_poles.y");
  }
  spec.axes[1] = PoleList{{-1, 1}, {-3, 0}};  // the conjugate must be on the same axis
  EXPECT_THROW(deal_poles(spec, 2, "design.observer_poles"), ScenarioError);
}

TEST(RealPolynomial, MultipliesConjugatePairsExactly) {
  const Eigen::VectorXd p = real_polynomial({{-1, 2}, {-3, 0}, {-1, -2}});
  Eigen::VectorXd expected(4);  // (l^2 + 2 l + 5)(l + 3) = l^3 + 5 l^2 + 11 l + 15
  expected << 1, 5, 11, 15;
  EXPECT_EQ(p, expected);
  EXPECT_THROW(real_polynomial({{-1, 2}}), std::invalid_argument);
}

// The x-axis design of the paper. cond(C) ~ 9, so the gain (entries up to ~170) is accurate to a
// few eps relative; the closed-loop eigenvalues are simple with condition numbers kappa <= 6.4e3,
// so their first-order error is <= kappa eps ||A + b k|| ~ 6.4e3 * 2.2e-16 * 250 ~ 4e-10
// (observed: 4e-12). 1e-8 relative is ~25x that pessimistic bound.
TEST(PlaceSingleInput, PlacesThePaperAugmentedAxisExactly) {
  const Augmented sys = paper_augmented(1.0);
  const PoleList poles = reals({-0.5, -0.8, -1.1, -1.4, -1.7, -2.0});
  const Eigen::RowVectorXd k = place_single_input(sys.A, sys.b, poles);
  const PoleList eig = sorted_poles(sys.A + sys.b * k);
  PoleList expected = poles;
  std::reverse(expected.begin(), expected.end());
  for (std::size_t i = 0; i < expected.size(); ++i) {
    EXPECT_LE(std::abs(eig[i] - expected[i]), 1e-8 * std::abs(expected[i])) << i;
  }
}

// A sextuple pole is a 6 x 6 Jordan block in closed loop: its computed eigenvalues scatter by
// eps^{1/6} ~ 2e-3, so the check is on the characteristic polynomial instead. Coefficients are
// binomials up to 20; 1e-10 relative covers the Faddeev-LeVerrier and gain rounding.
TEST(PlaceSingleInput, PlacesRepeatedPolesExactlyByCharacteristicPolynomial) {
  const Augmented sys = paper_augmented(2.0);
  const PoleList poles(6, Complex(-1.0, 0.0));
  const Eigen::RowVectorXd k = place_single_input(sys.A, sys.b, poles);
  const Eigen::VectorXd expected = real_polynomial(poles);  // (l + 1)^6
  const Eigen::VectorXd actual = charpoly(sys.A + sys.b * k);
  EXPECT_LE((actual - expected).cwiseAbs().maxCoeff(), 1e-10 * expected.cwiseAbs().maxCoeff())
      << actual.transpose();
}

TEST(PlaceSingleInput, PlacesComplexPoles) {
  const Augmented sys = paper_augmented(3.0);
  const PoleList poles{{-1, 0.5}, {-1, -0.5}, {-2, 1}, {-2, -1}, {-0.7, 0}, {-1.5, 0}};
  const Eigen::RowVectorXd k = place_single_input(sys.A, sys.b, poles);
  const Eigen::VectorXd actual = charpoly(sys.A + sys.b * k);
  const Eigen::VectorXd expected = real_polynomial(poles);
  EXPECT_LE((actual - expected).cwiseAbs().maxCoeff(), 1e-10 * expected.cwiseAbs().maxCoeff());
  const PoleList eig = sorted_poles(sys.A + sys.b * k);
  PoleList want = poles;
  std::sort(want.begin(), want.end(), [](Complex a, Complex b) {
    return a.real() != b.real() ? a.real() < b.real() : a.imag() < b.imag();
  });
  for (std::size_t i = 0; i < want.size(); ++i) EXPECT_LE(std::abs(eig[i] - want[i]), 1e-8 * std::abs(want[i]));
}

TEST(PlaceSingleInput, PlacesTheTwoStateObserverByDuality) {
  // L for A_io - L C: place (A_o^T, c^T), L = -k^T. Poles -1, -3 for k* = 1.
  Eigen::Matrix2d a;
  a << 0, 1, 0, -1;
  const Eigen::RowVectorXd k = place_single_input(a.transpose(), Eigen::Vector2d(1, 0), reals({-1, -3}));
  const Eigen::Vector2d L = -k.transpose();
  Eigen::RowVector2d c(1, 0);
  const PoleList eig = sorted_poles(a - L * c);
  EXPECT_NEAR(std::abs(eig[0] - Complex(-3, 0)), 0.0, 1e-12);
  EXPECT_NEAR(std::abs(eig[1] - Complex(-1, 0)), 0.0, 1e-12);
}

TEST(PlaceSingleInput, ThrowsForAnUncontrollablePair) {
  try {
    place_single_input(Eigen::Matrix2d::Identity(), Eigen::Vector2d(1, 1), reals({-1, -2}));
    FAIL() << "expected DesignError";
  } catch (const DesignError& e) {
    EXPECT_NE(std::string(e.what()).find("not controllable"), std::string::npos) << e.what();
  }
  // The augmented plant without the drone's input is uncontrollable too.
  const Augmented sys = paper_augmented(1.0);
  EXPECT_THROW(place_single_input(sys.A, Eigen::VectorXd::Unit(6, 2), reals({-1, -2, -3, -4, -5, -6})),
               DesignError);
}

// The drone's damping sits in the row its input drives: after the preliminary feedback it no
// longer enters the controllability matrix, so k* = 500 (before: "not controllable", rcond
// 9e-15) places as accurately as k* = 1. The gain cancels -k* to rounding eps * 500 ~ 1e-13,
// far inside the 1e-8 relative tolerance of the paper test above.
TEST(PlaceSingleInput, LargeDampingPlacesAccurately) {
  const PoleList poles = reals({-0.5, -0.8, -1.1, -1.4, -1.7, -2.0});
  for (double k_star : {450.0, 500.0, 1e4}) {
    const Augmented sys = paper_augmented(k_star);
    const Eigen::RowVectorXd k = place_single_input(sys.A, sys.b, poles);
    const PoleList eig = sorted_poles(sys.A + sys.b * k);
    PoleList expected = poles;
    std::reverse(expected.begin(), expected.end());
    for (std::size_t i = 0; i < expected.size(); ++i)
      EXPECT_LE(std::abs(eig[i] - expected[i]), 1e-8 * std::abs(expected[i])) << k_star << " " << i;
  }
}

// k* = 1e62 used to overflow the controllability matrix (k*^5 > 1e308) and crash inside
// JacobiSVD; 1e20 lost the poles to the cancellation -k* + (k* + k1) silently. Both are refused
// now by the backward check (the cancellation leaves a residual of the order of the poles).
TEST(PlaceSingleInput, HugeDampingIsRefusedNotCrashed) {
  const PoleList poles = reals({-0.5, -0.8, -1.1, -1.4, -1.7, -2.0});
  for (double k_star : {1e20, 1e62, 1e300}) {
    const Augmented sys = paper_augmented(k_star);
    try {
      place_single_input(sys.A, sys.b, poles);
      FAIL() << "expected DesignError for k* = " << k_star;
    } catch (const DesignError& e) {
      EXPECT_NE(std::string(e.what()).find("not achieved to working precision"), std::string::npos) << e.what();
    }
  }
  // The observer's gain grows like k*^2: refused long before it overflows.
  Eigen::Matrix2d a;
  a << 0, 1, 0, -1e62;
  EXPECT_THROW(place_single_input(a.transpose(), Eigen::Vector2d(1, 0), reals({-1, -3})), DesignError);
}

TEST(PlaceSingleInput, NonFiniteInputIsRefused) {
  Augmented sys = paper_augmented(1.0);
  sys.A(1, 1) = std::numeric_limits<double>::infinity();
  EXPECT_THROW(place_single_input(sys.A, sys.b, reals({-1, -2, -3, -4, -5, -6})), DesignError);
  sys = paper_augmented(1.0);
  sys.A(5, 4) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(place_single_input(sys.A, sys.b, reals({-1, -2, -3, -4, -5, -6})), DesignError);
  sys = paper_augmented(1.0);
  EXPECT_THROW(place_single_input(sys.A, sys.b, reals({-1, -2, -3, -4, -5, -std::numeric_limits<double>::infinity()})),
               DesignError);
}

}  // namespace
}  // namespace formpursuit
