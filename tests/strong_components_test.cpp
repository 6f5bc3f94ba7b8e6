// Strongly connected components of a matrix's dependency graph, in topological order.

#include <gtest/gtest.h>

#include <algorithm>
#include <vector>

#include "formpursuit/numerics/strong_components.hpp"

namespace formpursuit {
namespace {

using Eigen::Index;

SparseMatrixCSR from_entries(Index n, const std::vector<Eigen::Triplet<double, int>>& entries) {
  SparseMatrixCSR A(n, n);
  A.setFromTriplets(entries.begin(), entries.end());
  A.makeCompressed();
  return A;
}

// 0 <-> 1 a cycle that reads 2; 2 alone; 3 reads 0 and 4, 4 reads 3 (a second cycle); 5 reads
// nothing but holds a stored zero to 3 (no dependency). The diagonal is no dependency.
TEST(StrongComponents, CyclesAreComponentsAndDependenciesComeFirst) {
  const SparseMatrixCSR A = from_entries(6, {{0, 1, 1.0}, {1, 0, 2.0}, {1, 2, 3.0}, {2, 2, 4.0}, {3, 0, 5.0},
                                             {3, 4, 6.0}, {4, 3, 7.0}, {5, 3, 0.0}, {5, 5, 1.0}});
  const auto c = strongly_connected_components(A);
  std::vector<Index> position(6, -1);
  for (std::size_t k = 0; k < c.size(); ++k)
    for (Index i : c[k]) position[static_cast<std::size_t>(i)] = static_cast<Index>(k);
  ASSERT_EQ(c.size(), 4u);
  EXPECT_EQ(position[0], position[1]);
  EXPECT_EQ(position[3], position[4]);
  EXPECT_TRUE(std::is_sorted(c[static_cast<std::size_t>(position[0])].begin(), c[static_cast<std::size_t>(position[0])].end()));
  // Every dependency of a row is in its own component or an earlier one.
  for (Index r = 0; r < A.rows(); ++r)
    for (SparseMatrixCSR::InnerIterator it(A, r); it; ++it)
      if (it.value() != 0.0) {
        EXPECT_LE(position[static_cast<std::size_t>(it.col())], position[static_cast<std::size_t>(r)]);
      }
  EXPECT_LT(position[2], position[0]);
  EXPECT_LT(position[0], position[3]);
  // An uncompressed matrix gives the same components; a non-square one is refused.
  SparseMatrixCSR loose = A;
  loose.uncompress();
  EXPECT_EQ(strongly_connected_components(loose), c);
  EXPECT_THROW(strongly_connected_components(SparseMatrixCSR(2, 3)), std::invalid_argument);
}

}  // namespace
}  // namespace formpursuit
