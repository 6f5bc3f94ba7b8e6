// The shared numerics of numerics/affine_family.hpp, spectral.hpp and sylvester.hpp against
// closed forms: the one imaginary-axis-crossing routine (real and complex families), the
// NaN-safe abscissa maximum, and both Sylvester methods.
//
// Tolerances. A simple crossing is a simple generalised eigenvalue of a well-conditioned
// pencil: computed to a few eps relative, so 1e-12 (1 + |s|) holds with a wide margin. The
// crossing of a conjugate pair is a double root of the Kronecker pencil, which rounding splits
// by ~sqrt(eps) = 1.5e-8: those are checked to 1e-6, the acceptance tolerance of the routine.

#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <limits>
#include <vector>

#include <Eigen/SVD>
#include <cstdlib>
#include <utility>

#include "formpursuit/core/errors.hpp"
#include "formpursuit/numerics/affine_family.hpp"
#include "formpursuit/numerics/spectral.hpp"
#include "formpursuit/numerics/sylvester.hpp"

namespace formpursuit {
namespace {

using Complex = std::complex<double>;
using Eigen::MatrixXcd;
using Eigen::MatrixXd;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

// The damped oscillator A(w) = [0 1; -k -(c + w)]: eigenvalues with real part -(c + w) / 2 and
// det = k > 0 throughout, so the only crossing is the pair +-j sqrt(k) at w = -c, a double root
// of the Kronecker pencil (l1 + l2 = trace = 0), and (A0, -E) has no finite eigenvalue.
TEST(ImaginaryAxisCrossings, OscillatorPairCrossesAtMinusDamping) {
  const double k = 2.0, c = 1.0;
  const AffineFamily family{(MatrixXd(2, 2) << 0.0, 1.0, -k, -c).finished(),
                            (MatrixXd(2, 2) << 0.0, 0.0, 0.0, -1.0).finished()};
  const std::vector<double> cuts = imaginary_axis_crossings(family);
  ASSERT_FALSE(cuts.empty());
  for (double w : cuts) EXPECT_NEAR(w, -c, 1e-6) << "every candidate is the one crossing";
  // The abscissa changes sign there: Hurwitz above, not below.
  const AbscissaEvaluator ev({family});
  EXPECT_LT(ev.abscissa(-c + 1e-3), 0.0);
  EXPECT_GT(ev.abscissa(-c - 1e-3), 0.0);
}

// diag(w - 1, -2): a real eigenvalue through 0 at w = 1 (the small pencil finds it exactly);
// the Kronecker pencil also offers w = 3 (l1 + l2 = 0 with both real), a superfluous cut.
TEST(ImaginaryAxisCrossings, RealEigenvalueThroughZero) {
  const AffineFamily family{(MatrixXd(2, 2) << -1.0, 0.0, 0.0, -2.0).finished(),
                            (MatrixXd(2, 2) << 1.0, 0.0, 0.0, 0.0).finished()};
  const std::vector<double> cuts = imaginary_axis_crossings(family);
  int at_one = 0;
  for (double w : cuts) {
    if (std::abs(w - 1.0) <= 1e-12) ++at_one;
    EXPECT_TRUE(std::abs(w - 1.0) <= 1e-12 || std::abs(w - 3.0) <= 1e-12) << w;
  }
  EXPECT_GE(at_one, 1);
  EXPECT_TRUE(std::is_sorted(cuts.begin(), cuts.end()));
}

// diag(-1 + s + 2i, -3 + 2 s - i): eigenvalue 1 reaches the axis at s = 1 (at 2i), eigenvalue
// 2 at s = 1.5 (at -i). The mixed sums l1 + conj(l2) = -4 + 3 s + 3i never vanish for real s,
// and det M(s) = 0 only at complex s: exactly two crossings.
TEST(ImaginaryAxisCrossings, ComplexDiagonalFamily) {
  MatrixXcd M0 = MatrixXcd::Zero(2, 2), M1 = MatrixXcd::Zero(2, 2);
  M0(0, 0) = Complex(-1.0, 2.0);
  M0(1, 1) = Complex(-3.0, -1.0);
  M1(0, 0) = 1.0;
  M1(1, 1) = 2.0;
  const std::vector<double> cuts = imaginary_axis_crossings(ComplexAffineFamily{M0, M1});
  ASSERT_EQ(cuts.size(), 2u);
  EXPECT_NEAR(cuts[0], 1.0, 1e-12);
  EXPECT_NEAR(cuts[1], 1.5, 1e-12);
}

// A rotated complex 2 x 2 family (non-normal, a full M1): M(s) = V diag(l1(s), l2(s)) V^-1 has
// the crossings of its diagonal, whatever V.
TEST(ImaginaryAxisCrossings, ComplexFamilyIsSimilarityInvariant) {
  MatrixXcd V(2, 2);
  V << Complex(1.0, 0.5), Complex(0.3, 0.0), Complex(-0.2, 1.0), Complex(2.0, -0.4);
  MatrixXcd D0 = MatrixXcd::Zero(2, 2), D1 = MatrixXcd::Zero(2, 2);
  D0(0, 0) = Complex(-2.0, 1.0);  // l1 = -2 + 0.5 s + i: crossing at s = 4
  D1(0, 0) = 0.5;
  D0(1, 1) = Complex(1.0, -3.0);  // l2 = 1 - s - 3i: crossing at s = 1
  D1(1, 1) = -1.0;
  const MatrixXcd Vi = V.inverse();
  const std::vector<double> cuts = imaginary_axis_crossings(ComplexAffineFamily{V * D0 * Vi, V * D1 * Vi});
  ASSERT_EQ(cuts.size(), 2u);
  EXPECT_NEAR(cuts[0], 1.0, 1e-10);  // V's condition number (~3) costs a few digits
  EXPECT_NEAR(cuts[1], 4.0, 1e-10);
}

// The complex routine on a real family finds the real routine's simple crossings.
TEST(ImaginaryAxisCrossings, ComplexRoutineAgreesOnRealFamily) {
  const AffineFamily real{(MatrixXd(2, 2) << -1.0, 0.0, 0.0, -2.0).finished(),
                          (MatrixXd(2, 2) << 1.0, 0.0, 0.0, 0.0).finished()};
  const std::vector<double> a = imaginary_axis_crossings(real);
  const std::vector<double> b =
      imaginary_axis_crossings(ComplexAffineFamily{real.A0.cast<Complex>(), real.E.cast<Complex>()});
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t k = 0; k < a.size(); ++k) EXPECT_NEAR(a[k], b[k], 1e-12);
}

TEST(ImaginaryAxisCrossings, ConstantFamilyHasNone) {
  const AffineFamily family{(MatrixXd(2, 2) << -1.0, 3.0, 0.0, -2.0).finished(), MatrixXd::Zero(2, 2)};
  EXPECT_TRUE(imaginary_axis_crossings(family).empty());
}

TEST(ImaginaryAxisCrossings, RejectsMismatchedSizes) {
  EXPECT_THROW(imaginary_axis_crossings(AffineFamily{MatrixXd::Zero(2, 2), MatrixXd::Zero(3, 3)}),
               std::invalid_argument);
}

// sigma_min by LAPACK against closed forms (a unitary times a known diagonal: its singular
// values are the diagonal's moduli) and against Eigen's JacobiSVD, to the backward error of
// both, a few eps ||M||_2 (1e-14 of the largest here).
TEST(SmallestSingularValue, ClosedFormsAndJacobiAgree) {
  const Complex i(0.0, 1.0);
  // A 2 x 2 rotation (unitary) times diag(3, 0.25 i): singular values 3 and 0.25.
  const double c = std::cos(0.7), s = std::sin(0.7);
  MatrixXcd U(2, 2);
  U << c, -s * i, -s * i, c;
  MatrixXcd D = MatrixXcd::Zero(2, 2);
  D(0, 0) = 3.0;
  D(1, 1) = 0.25 * i;
  EXPECT_NEAR(smallest_singular_value(U * D), 0.25, 1e-14 * 3.0);
  // A singular matrix: sigma_min 0 to rounding.
  MatrixXcd S(3, 3);
  S << 1.0, 2.0 + i, 3.0, 2.0, 4.0 + 2.0 * i, 6.0, i, 0.5, -1.0;
  EXPECT_LT(smallest_singular_value(S), 1e-14 * S.norm());
  // Random square and rectangular matrices: JacobiSVD's smallest value.
  std::srand(7);
  for (const auto& [m, n] : {std::pair{6, 6}, std::pair{7, 4}, std::pair{4, 7}}) {
    const MatrixXcd M = MatrixXcd::Random(m, n);
    const double jacobi = Eigen::JacobiSVD<MatrixXcd>(M).singularValues().minCoeff();
    EXPECT_NEAR(smallest_singular_value(M), jacobi, 1e-14 * M.norm()) << m << " x " << n;
  }
  EXPECT_EQ(smallest_singular_value(MatrixXcd(0, 3)), 0.0);
  MatrixXcd bad = MatrixXcd::Identity(2, 2);
  bad(1, 0) = Complex(kNaN, 0.0);
  EXPECT_THROW(smallest_singular_value(bad), NumericalError);
}

TEST(MaxAbscissa, NanAnywhereIsNan) {
  // std::max drops a NaN in one argument order and keeps it in the other; max_abscissa never drops it.
  const std::vector<std::vector<double>> cases{{kNaN, -1.0, -2.0}, {-1.0, kNaN, -2.0}, {-1.0, -2.0, kNaN}};
  for (const auto& c : cases) {
    EXPECT_TRUE(std::isnan(max_abscissa(c)));
    EXPECT_FALSE(is_hurwitz(max_abscissa(c)));
  }
  EXPECT_EQ(std::max(std::max(-1.0, kNaN), -2.0), -1.0);  // the trap max_abscissa avoids
}

TEST(MaxAbscissa, MaximumAndEmpty) {
  EXPECT_EQ(max_abscissa(std::vector<double>{-3.0, -0.5, -kInf, -1.0}), -0.5);
  EXPECT_EQ(max_abscissa(std::vector<double>{}), -kInf);
  EXPECT_TRUE(is_hurwitz(-1e-300));
  EXPECT_FALSE(is_hurwitz(0.0));
}

TEST(MatrixAbscissa, ClosedForms) {
  EXPECT_EQ(matrix_abscissa(MatrixXd(0, 0)), -kInf);
  // [0 1; -2 -2]: eigenvalues -1 +- i.
  EXPECT_NEAR(matrix_abscissa((MatrixXd(2, 2) << 0.0, 1.0, -2.0, -2.0).finished()), -1.0, 1e-14);
}

TEST(SpectralRadius, ClosedForms) {
  EXPECT_EQ(spectral_radius(MatrixXd(0, 0)), 0.0);
  // [0 1; -2 -2]: eigenvalues -1 +- i, |.| = sqrt(2).
  EXPECT_NEAR(spectral_radius((MatrixXd(2, 2) << 0.0, 1.0, -2.0, -2.0).finished()), std::sqrt(2.0), 1e-14);
}

// Both methods solve A S - S U = R; a known S gives R, the solvers must give S back.
TEST(Sylvester, BothMethodsRecoverKnownSolution) {
  const MatrixXd A = (MatrixXd(3, 3) << -1.0, 2.0, 0.0, 0.0, -3.0, 1.0, 0.5, 0.0, -2.0).finished();
  const MatrixXd U = (MatrixXd(2, 2) << 0.0, 1.0, -1.0, 0.0).finished();  // +-i, disjoint from sigma(A)
  const MatrixXd S = (MatrixXd(3, 2) << 1.0, -2.0, 0.5, 3.0, -1.0, 0.25).finished();
  const MatrixXd R = A * S - S * U;
  for (SylvesterMethod m : {SylvesterMethod::schur, SylvesterMethod::kronecker}) {
    const SylvesterSolution sol = solve_sylvester(A, U, R, m);
    EXPECT_LE((sol.S - S).norm(), 1e-12);
    EXPECT_LE(sol.residual, 1e-12);
    EXPECT_GT(sol.separation, 0.5);  // min |lambda(A) - (+-i)| is about 1
  }
}

TEST(Sylvester, SeparationVanishesWhenSpectraMeet) {
  const MatrixXd A = (MatrixXd(2, 2) << 0.0, 1.0, -1.0, 0.0).finished();  // +-i
  const SylvesterSolution sol = solve_sylvester(A, A, MatrixXd::Zero(2, 2));
  EXPECT_LE(sol.separation, 1e-12);
  EXPECT_THROW(solve_sylvester(A, A, MatrixXd::Zero(3, 2)), std::invalid_argument);
}

}  // namespace
}  // namespace formpursuit
