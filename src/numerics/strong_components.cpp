#include "formpursuit/numerics/strong_components.hpp"

#include <algorithm>
#include <stdexcept>
#include <utility>

namespace formpursuit {

using Eigen::Index;

namespace {

/// The dependency graph of a compressed CSR matrix: row v's arcs are its stored entries, the
/// diagonal and exact zeros being slots without an arc.
struct DependencyArcs {
  const int* outer;
  const int* inner;
  const double* value;
  Index degree(Index v) const { return outer[v + 1] - outer[v]; }
  Index target(Index v, Index k) const {
    const Index p = outer[v] + k;
    return inner[p] == v || value[p] == 0.0 ? -1 : inner[p];
  }
};

}  // namespace

std::vector<std::vector<Index>> strongly_connected_components(const SparseMatrixCSR& matrix) {
  if (matrix.rows() != matrix.cols()) throw std::invalid_argument("strongly_connected_components: A must be square");
  // The walk reads the compressed arrays (outer[v + 1] ends row v).
  SparseMatrixCSR compressed;
  if (!matrix.isCompressed()) {
    compressed = matrix;
    compressed.makeCompressed();
  }
  const SparseMatrixCSR& A = matrix.isCompressed() ? matrix : compressed;
  // Tarjan emits a component after those it reads: dependencies first.
  return tarjan_components(A.rows(), DependencyArcs{A.outerIndexPtr(), A.innerIndexPtr(), A.valuePtr()});
}

}  // namespace formpursuit
