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
/// @throws DesignError if the Hamiltonian has eigenvalues on the imaginary axis or
///         U11 is singular (no stabilising solution).
Eigen::MatrixXd solve_care(const Eigen::Ref<const Eigen::MatrixXd>& A,
                           const Eigen::Ref<const Eigen::MatrixXd>& B,
                           const Eigen::Ref<const Eigen::MatrixXd>& Q);

/// The CARE residual ||A^T X + X A - X B B^T X + Q||_F (no normalisation), used to
/// verify a solution of solve_care.
double care_residual(const Eigen::Ref<const Eigen::MatrixXd>& A,
                     const Eigen::Ref<const Eigen::MatrixXd>& B,
                     const Eigen::Ref<const Eigen::MatrixXd>& Q,
                     const Eigen::Ref<const Eigen::MatrixXd>& X);

/// The target estimator's ARE for order n: solved per axis ((n+1) square) and
/// expanded by kron I3, then verified (residual, positive definiteness).
/// @throws DesignError if the solution fails verification.
RiccatiSolution solve_target_riccati(int order);

}  // namespace formpursuit
