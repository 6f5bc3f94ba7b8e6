#pragma once
/// @file
/// Riccati: the filter-type algebraic Riccati equation of the target estimator,
/// Theta Ups^T + Ups Theta - Theta Pi^T Pi Theta + I = 0 (model.md section 2, eq. 5).

#include <Eigen/Dense>

namespace formpursuit {

/// Solution of the filter ARE and the estimator gain derived from it.
struct RiccatiSolution {
  Eigen::MatrixXd Theta;  ///< symmetric positive definite solution
  Eigen::MatrixXd F;      ///< F = Theta Pi^T
  double residual{0.0};   ///< ||Theta Ups^T + Ups Theta - Theta Pi^T Pi Theta + I||_F
  double min_eigenvalue{0.0};  ///< smallest eigenvalue of Theta (> 0)
};

/// Solves A^T X + X A - X B B^T X + Q = 0 for the stabilising X = X^T >= 0 by the
/// ordered real Schur form of the Hamiltonian [[A, -B B^T], [-Q, -A^T]] (LAPACK dgees,
/// stable eigenvalues first), X = U21 U11^{-1}, symmetrised.
/// Eigenvalues with |Re| <= 1e-7 max(1, ||H||_F) count as on the axis; U11 is singular when
/// its reciprocal condition number is below 1e-12 (then ||X|| would exceed ~1e12).
/// The result is not verified here: see care_residual.
/// @param A  n x n,  B  n x p,  Q  n x n (symmetric).
/// @throws DesignError if LAPACK's dgees fails (the message names it and its info code), the
///         Hamiltonian has eigenvalues on the imaginary axis, fewer than n stable eigenvalues,
///         or U11 is singular (no stabilising solution).
/// @throws std::invalid_argument if the dimensions do not match.
Eigen::MatrixXd solve_care(const Eigen::Ref<const Eigen::MatrixXd>& A,
                           const Eigen::Ref<const Eigen::MatrixXd>& B,
                           const Eigen::Ref<const Eigen::MatrixXd>& Q);

/// The CARE residual ||A^T X + X A - X B B^T X + Q||_F (no normalisation), used to
/// verify a solution of solve_care.
double care_residual(const Eigen::Ref<const Eigen::MatrixXd>& A,
                     const Eigen::Ref<const Eigen::MatrixXd>& B,
                     const Eigen::Ref<const Eigen::MatrixXd>& Q,
                     const Eigen::Ref<const Eigen::MatrixXd>& X);

/// The target estimator's ARE for order n: solved per axis ((n+1) square: A = J_{n+1}^T,
/// B = e1, Q = I) and expanded to Theta = theta kron I3 (3(n+1) square, derivative-major like
/// Ups), F = Theta Pi^T (3(n+1) x 3); then verified on the full equation.
/// @throws DesignError if the residual exceeds 1e-8 (sqrt(3(n+1)) + 2 ||Theta||_F + ||Theta||_F^2)
///         or the smallest eigenvalue of Theta is not above 1e-12 times the largest.
/// @throws std::invalid_argument if order < 0.
RiccatiSolution solve_target_riccati(int order);

}  // namespace formpursuit
