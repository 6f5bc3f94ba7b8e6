#pragma once
// Shifted pattern: the CSR pattern and values of M = I - gamma A that both KLU paths factor
// (CVODE's linear systems and the GMRES preconditioner), built once, refilled per gamma.

#include <cstddef>
#include <vector>

#include "formpursuit/numerics/sparse.hpp"

namespace formpursuit::detail {

/// A's entries that `keep(i, j)` admits plus the whole diagonal, explicit even where A's is
/// zero (KLU pivots on it; SUNDIALS 6.4 goes quadratic without it), sorted columns per row.
/// Index: the integer type of the consumer (sunindextype for SUNDIALS, int for KLU).
template <class Index>
struct ShiftedPattern {
  std::vector<Index> row_ptr, col_idx, diag_pos;
  std::vector<double> a_values;  ///< A on the pattern (0 on an added diagonal)
  std::vector<bool> added;       ///< row i's diagonal entry was added (A stores none)
  long dropped{0};               ///< entries of A that keep() refused

  template <class Keep>
  ShiftedPattern(const SparseMatrixCSR& A, Keep keep) {
    const Eigen::Index n = A.rows();
    row_ptr.assign(static_cast<std::size_t>(n) + 1, 0);
    diag_pos.assign(static_cast<std::size_t>(n), -1);
    added.assign(static_cast<std::size_t>(n), false);
    col_idx.reserve(static_cast<std::size_t>(A.nonZeros() + n));
    a_values.reserve(col_idx.capacity());
    for (Eigen::Index i = 0; i < n; ++i) {
      bool diag_done = false;
      auto push = [&](Eigen::Index j, double v) {
        if (j == i) diag_pos[static_cast<std::size_t>(i)] = static_cast<Index>(col_idx.size());
        col_idx.push_back(static_cast<Index>(j));
        a_values.push_back(v);
      };
      // Eigen keeps compressed inner indices sorted; merge the diagonal in its place.
      for (SparseMatrixCSR::InnerIterator it(A, i); it; ++it) {
        if (!diag_done && it.col() >= i) {
          if (it.col() > i) {
            push(i, 0.0);
            added[static_cast<std::size_t>(i)] = true;
          }
          diag_done = true;
        }
        if (it.col() != i && !keep(i, it.col())) {
          ++dropped;
          continue;
        }
        push(it.col(), it.value());
      }
      if (!diag_done) {
        push(i, 0.0);
        added[static_cast<std::size_t>(i)] = true;
      }
      row_ptr[static_cast<std::size_t>(i) + 1] = static_cast<Index>(col_idx.size());
    }
  }

  std::size_t nonzeros() const { return a_values.size(); }

  /// f = A x from the pattern's arrays (so no copy of A is needed beside them), with the same
  /// products in the same order as Eigen 3.4's CSR product `f.noalias() = A * x`: per row
  /// tmp = 0, tmp += a_ij x_j over A's stored entries in column order (an added diagonal is
  /// skipped, a stored zero is not), then f_i = 0 + tmp (Eigen's `res += alpha * tmp` on a
  /// zeroed result, which also turns a -0 sum into +0). Hence bit for bit Eigen's result
  /// (test ShiftedPattern.ProductHasTheBitsOfEigensProduct). x and f must not alias.
  void a_product(const double* x, double* f) const {
    const double* a = a_values.data();
    const std::size_t n = diag_pos.size();
    for (std::size_t i = 0; i < n; ++i) {
      const auto skip = added[i] ? static_cast<std::size_t>(diag_pos[i]) : static_cast<std::size_t>(-1);
      double tmp = 0.0;
      const auto end = static_cast<std::size_t>(row_ptr[i + 1]);
      for (auto k = static_cast<std::size_t>(row_ptr[i]); k < end; ++k)
        if (k != skip) tmp += a[k] * x[col_idx[k]];
      f[i] = 0.0 + tmp;
    }
  }

  /// out[k] = the k-th value of I - gamma A on the pattern (nonzeros() entries).
  void shifted_values(double gamma, double* out) const {
    for (std::size_t k = 0; k < a_values.size(); ++k) out[k] = -gamma * a_values[k];
    for (Index k : diag_pos) out[static_cast<std::size_t>(k)] += 1.0;
  }
};

}  // namespace formpursuit::detail
