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

// The graph form: arcs in slot order, -1 slots skipped, components in emission order (each after
// every component it reaches), the roots tried 0, 1, ... .
struct ListArcs {
  std::vector<std::vector<Index>> out;
  std::size_t degree(Index v) const { return out[static_cast<std::size_t>(v)].size(); }
  Index target(Index v, Index k) const { return out[static_cast<std::size_t>(v)][static_cast<std::size_t>(k)]; }
};

TEST(StrongComponents, GraphFormEmitsEachComponentAfterTheOnesItReaches) {
  // 0 -> 1 -> 2 -> 1 (the cycle {1, 2}), 0 -> 3 (a slot -1 before it: no arc), 4 alone.
  const ListArcs g{{{1, -1, 3}, {2}, {1}, {}, {}}};
  const auto c = tarjan_components(5, g);
  const std::vector<std::vector<Index>> expected{{1, 2}, {3}, {0}, {4}};
  EXPECT_EQ(c, expected);
  // The matrix form is the graph form on "row reads column": the same components.
  const SparseMatrixCSR A = from_entries(5, {{0, 1, 1.0}, {0, 3, 1.0}, {1, 2, 1.0}, {2, 1, 1.0}, {4, 4, 2.0}});
  EXPECT_EQ(strongly_connected_components(A), expected);
  // A long chain: no recursion, so no stack overflow at 200,000 nodes (a recursive walk overflows the 8 MB stack well before).
  ListArcs chain;
  chain.out.resize(200'000);
  for (Index v = 0; v + 1 < 200'000; ++v) chain.out[static_cast<std::size_t>(v)] = {v + 1};
  const auto long_chain = tarjan_components(200'000, chain);
  ASSERT_EQ(long_chain.size(), 200'000u);
  EXPECT_EQ(long_chain.front(), std::vector<Index>{199'999});
  EXPECT_EQ(long_chain.back(), std::vector<Index>{0});
}

}  // namespace
}  // namespace formpursuit
