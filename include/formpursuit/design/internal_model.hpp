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

/// Eigenvalues of a small real matrix with their indices, decided by ranks rather than by
/// comparing computed eigenvalues (those of a Jordan block of size k scatter like eps^{1/k}).
///
/// Computed eigenvalues within `cluster_tol` of each other (single linkage, relative to
/// s = max(1, ||M||_2)) form a candidate eigenvalue l = their mean (well-conditioned even when
/// the individual eigenvalues are not). The nullities nu_k of (M - l I)^k, k = 1, 2, ...,
/// are computed by staircase deflation (SVD of M - l I, restriction to the complement of its
/// numerical kernel, repeat), counting singular values <= `rank_tol` s as zero; then
/// multiplicity = nu_inf = n - (final rank of (M - l I)^k) and index = the first k with
/// nu_k = nu_inf. A candidate is accepted if the multiplicity equals its number of computed
/// eigenvalues and its spread is compatible with rounding; otherwise it is split (with a
/// 100x tighter tolerance) or grown by the nearest remaining eigenvalues. Conjugate pairs get
/// identical structure. Sorted by real part descending, |imag| ascending, +imag first.
/// @throws DesignError if the structure stays ambiguous (eigenvalues closer than about
///         rank_tol s that the ranks cannot separate), std::invalid_argument if M is not square.
std::vector<EigenvalueIndex> eigenvalue_indices(const Eigen::Ref<const Eigen::MatrixXd>& M,
                                                double cluster_tol = 1e-4,
                                                double rank_tol = 1e-8);

/// Monic polynomial coefficients, highest power first, of prod (l - value)^index
/// (complex products with conjugate factors adjacent; the real part is returned).
/// @throws std::invalid_argument if the roots are not closed under conjugation.
Eigen::VectorXd polynomial_from_roots(const std::vector<EigenvalueIndex>& roots);

/// Evaluates q(M) = M^m + alpha_1 M^{m-1} + ... + alpha_m I (Horner); `monic` is highest
/// power first (its leading coefficient is used as given).
/// @throws std::invalid_argument if M is not square.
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
/// The zero eigenvalue gets index max(index in Phi, n+1); an eigenvalue of Phi within
/// 1e-8 max(1, ||Phi||_2) of 0 is taken as 0 (the resolution of the rank test).
/// Verified by ||q(Ups_i)||_F / max(1, ||Ups_i||_F)^m <= 1e-8.
/// @throws DesignError if Phi has an eigenvalue with negative real part (model.md section 4
///         requires Re >= 0) or q(Ups_i) fails verification.
/// @throws std::invalid_argument if Phi is not square or target_order < 0.
InternalModel internal_model(const Eigen::Ref<const Eigen::MatrixXd>& Phi, int target_order);

}  // namespace formpursuit
