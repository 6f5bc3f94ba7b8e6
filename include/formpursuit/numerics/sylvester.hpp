#pragma once
/// @file
/// Sylvester equations A S - S U = R (the regulator equations of model.md section 6 and the
/// feedforward baseline's steady state of section 8), solvable iff sigma(A) and sigma(U) are
/// disjoint.

#include <Eigen/Dense>
#include <complex>
#include <vector>

namespace formpursuit {

/// How to solve A S - S U = R.
enum class SylvesterMethod {
  /// Bartels-Stewart on the real Schur forms A = Q T Q^T, U = V W V^T (T, W upper
  /// quasi-triangular, Eigen's RealSchur): Y = Q^T S V solves T Y - Y W = Q^T R V, the
  /// quasi-triangular equation solved by LAPACK's dtrsyl (block back substitution over the 1 x 1
  /// and 2 x 2 diagonal blocks of T and W), and S = Q Y V^T. O(n^3 + d^3) in real arithmetic:
  /// about a quarter of the complex Schur method's work. The default. If Eigen's real Schur
  /// iteration does not converge, the complex Schur method is used instead.
  schur,
  /// Bartels-Stewart on the complex Schur forms A = Q T Q^*, U = V W V^*: column k of
  /// Y = Q^* S V solves (T - W_kk I) y_k = (Q^* R V)_k + sum_{j<k} W_jk y_j. O(n^3 + d^3).
  /// The default before the real Schur method; kept as its reference (the two agree to the
  /// equation's conditioning: numerics tests).
  complex_schur,
  /// vec(A S - S U) = (I_d kron A - U^T kron I_n) vec(S), solved by full-pivot LU: O((n d)^3),
  /// for the small feedforward systems (6 x d) whose reported digits were computed this way.
  kronecker,
};

struct SylvesterSolution {
  Eigen::MatrixXd S;      ///< n x d
  /// min |lambda_i(A) - mu_j(U)|: the separation that decides solvability (0: not solvable).
  /// With `schur` the eigenvalues are those of the real Schur forms (below).
  double separation{0.0};
  double residual{0.0};   ///< ||A S - S U - R||_F
  /// With `schur` (when the real Schur form converged): the eigenvalues of A read from its real
  /// Schur form T exactly as Eigen's EigenSolver reads them (T's diagonal, and (t11 + t22) / 2
  /// +- i sqrt(|p^2 + t21 t12|) for a 2 x 2 block), in T's order: the same values, bit for bit,
  /// as Eigen::EigenSolver<MatrixXd>(A, false).eigenvalues() (T does not depend on whether the
  /// Schur vectors are accumulated), so a caller that also needs sigma(A) need not compute it
  /// again. Empty otherwise.
  std::vector<std::complex<double>> eigenvalues_A;
};

/// Solves A S - S U = R (A n x n, U d x d, R n x d).
/// @throws std::invalid_argument if the sizes do not match.
SylvesterSolution solve_sylvester(const Eigen::MatrixXd& A, const Eigen::MatrixXd& U, const Eigen::MatrixXd& R,
                                  SylvesterMethod method = SylvesterMethod::schur);

}  // namespace formpursuit
