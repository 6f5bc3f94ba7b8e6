#pragma once
/// @file
/// Internal model: the minimal polynomial q of Ups_i (model.md section 5, eq. 24-27) and
/// its companion realisation g1, g2, G_i1 = I3 kron g1, G_i2 = I3 kron g2.

#include <Eigen/Dense>
#include <complex>
#include <vector>

namespace formpursuit {

/// An eigenvalue of a matrix with the size of its largest Jordan block (its index).
struct EigenvalueIndex {
  std::complex<double> value;
  int index{1};
  int algebraic_multiplicity{1};
};

/// Eigenvalues of a small real matrix with their indices, decided by the ranks of
/// (M - l I)^k: computed eigenvalues within `cluster_tol` (relative to max(1, ||M||))
/// are one eigenvalue; the index is the smallest k with rank (M - l I)^k = n - multiplicity.
/// Ranks use singular values above `rank_tol * max(1, ||M||)^k`.
std::vector<EigenvalueIndex> eigenvalue_indices(const Eigen::Ref<const Eigen::MatrixXd>& M,
                                                double cluster_tol = 1e-6,
                                                double rank_tol = 1e-8);

/// Monic polynomial coefficients, highest power first, of prod (l - value)^index.
Eigen::VectorXd polynomial_from_roots(const std::vector<EigenvalueIndex>& roots);

/// Evaluates q(M) = M^m + alpha_1 M^{m-1} + ... + alpha_m I (Horner).
Eigen::MatrixXd evaluate_polynomial(const Eigen::VectorXd& monic, const Eigen::Ref<const Eigen::MatrixXd>& M);

struct InternalModel {
  Eigen::VectorXd min_poly;  ///< monic, highest power first, size m + 1
  int m{0};                  ///< degree n_mi
  Eigen::MatrixXd g1;        ///< m x m companion: superdiagonal ones, last row -alpha reversed
  Eigen::VectorXd g2;        ///< col(0, ..., 0, 1)
  Eigen::MatrixXd G1;        ///< I3 kron g1 (3m x 3m, axis by axis)
  Eigen::MatrixXd G2;        ///< I3 kron g2 (3m x 3)
  double verification{0.0};  ///< ||q(Ups_i)||_F / max(1, ||Ups_i||_F)^m
};

/// The internal model of Ups_i = blockdiag(Phi, J_{n+1} kron I3): q = lcm(minpoly(Phi),
/// l^{n+1}); the factor l^{n+1} is exact, only Phi's Jordan structure is decided numerically.
/// @throws DesignError if Phi has an eigenvalue with negative real part (model.md section 4
///         requires Re >= 0) or q(Ups_i) fails verification.
InternalModel internal_model(const Eigen::Ref<const Eigen::MatrixXd>& Phi, int target_order);

}  // namespace formpursuit
