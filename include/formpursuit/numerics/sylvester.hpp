#pragma once
/// @file
/// Sylvester equations A S - S U = R (the regulator equations of model.md section 6 and the
/// feedforward baseline's steady state of section 8), solvable iff sigma(A) and sigma(U) are
/// disjoint.

#include <Eigen/Dense>

namespace formpursuit {

/// How to solve A S - S U = R.
enum class SylvesterMethod {
  /// Bartels-Stewart on the complex Schur forms A = Q T Q^*, U = V W V^*: column k of
  /// Y = Q^* S V solves (T - W_kk I) y_k = (Q^* R V)_k + sum_{j<k} W_jk y_j. O(n^3 + d^3).
  schur,
  /// vec(A S - S U) = (I_d kron A - U^T kron I_n) vec(S), solved by full-pivot LU: O((n d)^3),
  /// for the small feedforward systems (6 x d) whose reported digits were computed this way.
  kronecker,
};

struct SylvesterSolution {
  Eigen::MatrixXd S;      ///< n x d
  /// min |lambda_i(A) - mu_j(U)|: the separation that decides solvability (0: not solvable).
  double separation{0.0};
  double residual{0.0};   ///< ||A S - S U - R||_F
};

/// Solves A S - S U = R (A n x n, U d x d, R n x d).
/// @throws std::invalid_argument if the sizes do not match.
SylvesterSolution solve_sylvester(const Eigen::MatrixXd& A, const Eigen::MatrixXd& U, const Eigen::MatrixXd& R,
                                  SylvesterMethod method = SylvesterMethod::schur);

}  // namespace formpursuit
