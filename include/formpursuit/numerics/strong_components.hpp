#pragma once
/// @file
/// Strongly connected components of a sparse matrix's dependency graph (row i depends on
/// column j when A(i, j) != 0), in a topological order. Permuted to that order, A is block
/// lower triangular with the components as diagonal blocks, so sigma(A) is the union of the
/// blocks' spectra and expm(A h) is block lower triangular in the same way.

#include <Eigen/Core>
#include <vector>

#include "formpursuit/numerics/sparse.hpp"

namespace formpursuit {

/// Tarjan's algorithm (iterative, so no recursion depth limit) on "i depends on j" for the
/// entries A(i, j) that are not exactly 0 (stored zeros and the diagonal are no dependency).
/// Each component lists its indices ascending; the components come in a topological order
/// with dependencies first: if a row of component X reads a column of component Y != X, Y
/// comes before X.
/// @throws std::invalid_argument unless A is square.
std::vector<std::vector<Eigen::Index>> strongly_connected_components(const SparseMatrixCSR& A);

}  // namespace formpursuit
