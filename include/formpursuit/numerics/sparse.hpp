#pragma once
/// @file
/// The sparse matrix type of the whole library: compressed sparse rows with int indices, the
/// storage SUNDIALS' CSR matrices and KLU take without conversion.

#include <Eigen/SparseCore>

namespace formpursuit {

/// Row-major (CSR) sparse matrix of doubles with int indices.
using SparseMatrixCSR = Eigen::SparseMatrix<double, Eigen::RowMajor, int>;

}  // namespace formpursuit
