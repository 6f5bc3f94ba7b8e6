#include "formpursuit/numerics/sylvester.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <complex>
#include <limits>
#include <stdexcept>

#include "formpursuit/numerics/spectral.hpp"

namespace formpursuit {
namespace {

using Complex = std::complex<double>;
using CMatrix = Eigen::MatrixXcd;
using Eigen::Index;
using Eigen::MatrixXd;
constexpr double kNoSeparation = std::numeric_limits<double>::infinity();  // until a pair of eigenvalues is seen

SylvesterSolution schur_solve(const MatrixXd& A, const MatrixXd& U, const MatrixXd& R) {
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
  SylvesterSolution sol = method == SylvesterMethod::schur ? schur_solve(A, U, R) : kronecker_solve(A, U, R);
  sol.residual = (A * sol.S - sol.S * U - R).norm();
  return sol;
}

}  // namespace formpursuit
