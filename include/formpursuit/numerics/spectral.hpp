#pragma once
/// @file
/// Spectral: eigenvalue kernels shared by every stage that decides stability (analyze,
/// robust, sweep, montecarlo), so that they cannot disagree.

#include <Eigen/Dense>
#include <complex>
#include <vector>

namespace formpursuit {

/// Largest real part of a set of eigenvalues (-inf for an empty set).
double spectral_abscissa(const std::vector<std::complex<double>>& eigenvalues);

/// Eigenvalues of a real square matrix sorted by real part descending, then imag ascending.
std::vector<std::complex<double>> sorted_eigenvalues(const Eigen::Ref<const Eigen::MatrixXd>& M);

}  // namespace formpursuit
