#pragma once
/// @file
/// Spectral: eigenvalue kernels shared by every stage that decides stability (analyze,
/// robust, sweep, montecarlo), so that they cannot disagree.

#include <Eigen/Dense>
#include <complex>
#include <span>
#include <vector>

namespace formpursuit {

/// Largest real part of a set of eigenvalues (-inf for an empty set).
double spectral_abscissa(const std::vector<std::complex<double>>& eigenvalues);

/// Eigenvalues of a real square matrix sorted by real part descending, then imag ascending.
/// @throws NumericalError if the QR iteration does not converge.
std::vector<std::complex<double>> sorted_eigenvalues(const Eigen::Ref<const Eigen::MatrixXd>& M);

/// Sorts eigenvalues in sorted_eigenvalues' order (real part descending, then imag ascending):
/// for eigenvalues computed elsewhere (e.g. from a real Schur form another solver computed).
void sort_eigenvalues(std::vector<std::complex<double>>& eigenvalues);

/// Eigenvalues of a complex square matrix (unsorted).
/// @throws NumericalError if the QR iteration does not converge.
std::vector<std::complex<double>> complex_eigenvalues(const Eigen::Ref<const Eigen::MatrixXcd>& M);

/// max Re sigma(M) of a real square matrix; -inf for a 0 x 0 matrix (no modes, nothing unstable).
/// @throws NumericalError if the QR iteration does not converge.
double matrix_abscissa(const Eigen::Ref<const Eigen::MatrixXd>& M);

/// max |sigma(M)| of a real square matrix (the sampled-data counterpart of the abscissa); 0 for
/// a 0 x 0 matrix.
/// @throws NumericalError if the QR iteration does not converge.
double spectral_radius(const Eigen::Ref<const Eigen::MatrixXd>& M);

/// sigma_min(M) of a complex m x n matrix, the smallest of its min(m, n) singular values (0 for
/// an empty matrix): LAPACK's zgesvd without singular vectors (bidiagonalisation and implicit
/// QR, backward stable: the result is within ~eps ||M||_2 of the exact one, as Eigen's
/// JacobiSVD's, at a fraction of its cost).
/// @throws NumericalError if the QR iteration does not converge or M has a non-finite entry.
double smallest_singular_value(const Eigen::Ref<const Eigen::MatrixXcd>& M);

/// The abscissa of a block-triangular (or block-diagonal) system from the abscissas of its
/// diagonal blocks: their maximum, -inf for none, and NaN if any is NaN. Why NaN-safe:
/// std::max silently drops a NaN depending on the argument order, and a NaN abscissa (an
/// unusable parameter value) must never read as stable.
double max_abscissa(std::span<const double> abscissas);

/// sigma(M) in the open left half plane: abscissa < 0 (false for NaN).
inline bool is_hurwitz(double abscissa) { return abscissa < 0.0; }

}  // namespace formpursuit
