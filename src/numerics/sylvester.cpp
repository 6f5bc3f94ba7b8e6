#include "formpursuit/numerics/sylvester.hpp"

#include <lapacke.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <complex>
#include <limits>
#include <optional>
#include <stdexcept>
#include <string>

#include "formpursuit/numerics/spectral.hpp"

namespace formpursuit {
namespace {

using Complex = std::complex<double>;
using CMatrix = Eigen::MatrixXcd;
using Eigen::Index;
using Eigen::MatrixXd;
constexpr double kNoSeparation = std::numeric_limits<double>::infinity();  // until a pair of eigenvalues is seen

/// The eigenvalues of a real Schur form T (upper quasi-triangular, 2 x 2 diagonal blocks for
/// complex pairs), read as Eigen's EigenSolver reads them (EigenSolver.h, Eigen 3.4): a 1 x 1
/// block gives t_ii; a 2 x 2 block gives t22 + p +- i z with p = (t11 - t22) / 2 and
/// z = sqrt(|p^2 + t21 t12|), computed scaled by max(|p|, |t21|, |t12|) against overflow. The
/// same operations in the same order, so the same bits. Empty if one is not finite (where
/// EigenSolver reports NumericalIssue).
std::vector<Complex> sylvester_schur_eigenvalues(const MatrixXd& T) {
  const Index n = T.rows();
  std::vector<Complex> out(static_cast<std::size_t>(n));
  Index i = 0;
  while (i < n) {
    if (i == n - 1 || T(i + 1, i) == 0.0) {
      out[static_cast<std::size_t>(i)] = Complex(T(i, i), 0.0);
      if (!std::isfinite(T(i, i))) return {};
      ++i;
    } else {
      const double p = 0.5 * (T(i, i) - T(i + 1, i + 1));
      double t0 = T(i + 1, i), t1 = T(i, i + 1);
      const double maxval = std::max(std::abs(p), std::max(std::abs(t0), std::abs(t1)));
      t0 /= maxval;
      t1 /= maxval;
      const double p0 = p / maxval;
      const double z = maxval * std::sqrt(std::abs(p0 * p0 + t0 * t1));
      const Complex a(T(i + 1, i + 1) + p, z), b(T(i + 1, i + 1) + p, -z);
      if (!std::isfinite(a.real()) || !std::isfinite(a.imag())) return {};
      out[static_cast<std::size_t>(i)] = a;
      out[static_cast<std::size_t>(i + 1)] = b;
      i += 2;
    }
  }
  return out;
}

/// SylvesterMethod::schur: the real Schur forms A = Q T Q^T and U = V W V^T (Eigen's
/// RealSchur, Francis double-shift QR), F = Q^T R V, then T Y - Y W = scale F by LAPACK's
/// dtrsyl (ISGN = -1; scale <= 1 is dtrsyl's guard against overflow, 1 unless the solution
/// would overflow) and S = Q (Y / scale) V^T. The separation is min |lambda - mu| over the
/// eigenvalues of T and W. dtrsyl reports INFO = 1 when T and W have (nearly) common
/// eigenvalues and it perturbed a diagonal block to go on: the separation, small then, is what
/// decides solvability (as for the complex method), so that is not an error here.
/// nullopt when a real Schur iteration does not converge or an eigenvalue is not finite: the
/// caller falls back to the complex method.
std::optional<SylvesterSolution> real_schur_solve(const MatrixXd& A, const MatrixXd& U, const MatrixXd& R) {
  const Index n = A.rows(), d = U.rows();
  SylvesterSolution sol;
  sol.separation = kNoSeparation;
  if (n == 0) {
    sol.S = MatrixXd::Zero(0, d);
    return sol;
  }
  const Eigen::RealSchur<MatrixXd> sa(A, /*computeU=*/true);
  if (sa.info() != Eigen::Success) return std::nullopt;
  sol.eigenvalues_A = sylvester_schur_eigenvalues(sa.matrixT());
  if (sol.eigenvalues_A.empty()) return std::nullopt;
  if (d == 0) {
    sol.S = MatrixXd::Zero(n, 0);
    return sol;
  }
  const Eigen::RealSchur<MatrixXd> su(U, /*computeU=*/true);
  if (su.info() != Eigen::Success) return std::nullopt;
  const std::vector<Complex> mu = sylvester_schur_eigenvalues(su.matrixT());
  if (mu.empty()) return std::nullopt;
  for (const Complex& a : sol.eigenvalues_A)
    for (const Complex& u : mu) sol.separation = std::min(sol.separation, std::abs(a - u));
  MatrixXd Y = sa.matrixU().transpose() * R * su.matrixU();
  double scale = 1.0;
  // The _work variant: no NaN scan of the inputs (the Schur forms are finite here).
  const lapack_int info =
      LAPACKE_dtrsyl_work(LAPACK_COL_MAJOR, 'N', 'N', -1, static_cast<lapack_int>(n), static_cast<lapack_int>(d),
                          sa.matrixT().data(), static_cast<lapack_int>(n), su.matrixT().data(),
                          static_cast<lapack_int>(d), Y.data(), static_cast<lapack_int>(n), &scale);
  if (info < 0) throw std::logic_error("solve_sylvester: dtrsyl rejected argument " + std::to_string(-info));
  if (scale != 1.0) Y /= scale;
  sol.S = sa.matrixU() * Y * su.matrixU().transpose();
  return sol;
}

SylvesterSolution complex_schur_solve(const MatrixXd& A, const MatrixXd& U, const MatrixXd& R) {
  Eigen::ComplexSchur<CMatrix> sa(A.cast<Complex>()), su(U.cast<Complex>());
  const CMatrix& T = sa.matrixT();
  const CMatrix& W = su.matrixT();
  const CMatrix F = sa.matrixU().adjoint() * R.cast<Complex>() * su.matrixU();
  CMatrix Y(A.rows(), U.rows());
  SylvesterSolution sol;
  sol.separation = kNoSeparation;
  for (Index k = 0; k < U.rows(); ++k) {
    Eigen::VectorXcd rhs = F.col(k);
    for (Index j = 0; j < k; ++j) rhs += W(j, k) * Y.col(j);
    CMatrix Tk = T;
    Tk.diagonal().array() -= W(k, k);
    sol.separation = std::min(sol.separation, Tk.diagonal().cwiseAbs().minCoeff());
    Y.col(k) = Tk.triangularView<Eigen::Upper>().solve(rhs);
  }
  sol.S = (sa.matrixU() * Y * su.matrixU().adjoint()).real();
  return sol;
}

SylvesterSolution kronecker_solve(const MatrixXd& A, const MatrixXd& U, const MatrixXd& R) {
  const Index n = A.rows(), m = U.rows();
  MatrixXd K = MatrixXd::Zero(n * m, n * m);
  for (Index j = 0; j < m; ++j) {
    K.block(j * n, j * n, n, n) += A;
    for (Index k = 0; k < m; ++k) K.block(j * n, k * n, n, n) -= U(k, j) * MatrixXd::Identity(n, n);
  }
  const Eigen::VectorXd x = K.fullPivLu().solve(Eigen::Map<const Eigen::VectorXd>(R.data(), R.size()));
  SylvesterSolution sol;
  sol.S = Eigen::Map<const MatrixXd>(x.data(), n, m);
  sol.separation = kNoSeparation;
  const auto la = complex_eigenvalues(A.cast<Complex>()), lu = complex_eigenvalues(U.cast<Complex>());
  for (const Complex& a : la)
    for (const Complex& u : lu) sol.separation = std::min(sol.separation, std::abs(a - u));
  return sol;
}

}  // namespace

SylvesterSolution solve_sylvester(const MatrixXd& A, const MatrixXd& U, const MatrixXd& R, SylvesterMethod method) {
  if (A.rows() != A.cols() || U.rows() != U.cols() || R.rows() != A.rows() || R.cols() != U.rows())
    throw std::invalid_argument("solve_sylvester: A must be n x n, U d x d and R n x d");
  SylvesterSolution sol;
  std::optional<SylvesterSolution> real;
  if (method == SylvesterMethod::schur) real = real_schur_solve(A, U, R);
  if (real)
    sol = std::move(*real);
  else
    sol = method == SylvesterMethod::kronecker ? kronecker_solve(A, U, R) : complex_schur_solve(A, U, R);
  sol.residual = (A * sol.S - sol.S * U - R).norm();
  return sol;
}

}  // namespace formpursuit
