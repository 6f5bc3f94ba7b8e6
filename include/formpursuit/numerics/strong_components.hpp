#pragma once
/// @file
/// Strongly connected components of a sparse matrix's dependency graph (row i depends on
/// column j when A(i, j) != 0), in a topological order. Permuted to that order, A is block
/// lower triangular with the components as diagonal blocks, so sigma(A) is the union of the
/// blocks' spectra and expm(A h) is block lower triangular in the same way.

#include <Eigen/Core>
#include <algorithm>
#include <utility>
#include <vector>

#include "formpursuit/numerics/sparse.hpp"

namespace formpursuit {

/// Tarjan's algorithm (iterative, so no recursion depth limit) on a graph of n nodes given
/// by `graph.degree(v)` (the number of arc slots of node v) and `graph.target(v, k)` for
/// k < degree(v) (the head of v's k-th arc, or -1 when that slot is no arc), followed in that
/// order from the roots 0, 1, ..., n - 1. The components come in Tarjan's emission order: each
/// one after every component it reaches. Each lists its nodes ascending. The one home of the
/// algorithm: the matrix form below and the communication graph's (network/graph) use it.
/// Targets must lie in [0, n) (the callers' graphs are square by construction).
template <class Graph>
std::vector<std::vector<Eigen::Index>> tarjan_components(Eigen::Index n, const Graph& graph) {
  using Eigen::Index;
  std::vector<Index> index(static_cast<std::size_t>(n), -1), low(static_cast<std::size_t>(n), 0);
  std::vector<char> on_stack(static_cast<std::size_t>(n), 0);
  std::vector<Index> stack;
  std::vector<std::pair<Index, Index>> call;  // (node, next arc slot of it)
  std::vector<std::vector<Index>> components;
  Index counter = 0;
  for (Index root = 0; root < n; ++root) {
    if (index[static_cast<std::size_t>(root)] >= 0) continue;
    call.emplace_back(root, 0);
    index[static_cast<std::size_t>(root)] = low[static_cast<std::size_t>(root)] = counter++;
    stack.push_back(root);
    on_stack[static_cast<std::size_t>(root)] = 1;
    while (!call.empty()) {
      auto& [v, k] = call.back();
      const auto vs = static_cast<std::size_t>(v);
      bool descended = false;
      for (const Index degree = static_cast<Index>(graph.degree(v)); k < degree;) {
        const Index w = graph.target(v, k++);
        if (w < 0) continue;
        const auto ws = static_cast<std::size_t>(w);
        if (index[ws] < 0) {
          index[ws] = low[ws] = counter++;
          stack.push_back(w);
          on_stack[ws] = 1;
          call.emplace_back(w, 0);
          descended = true;
          break;
        }
        if (on_stack[ws]) low[vs] = std::min(low[vs], index[ws]);
      }
      if (descended) continue;
      if (low[vs] == index[vs]) {
        std::vector<Index> component;
        Index w;
        do {
          w = stack.back();
          stack.pop_back();
          on_stack[static_cast<std::size_t>(w)] = 0;
          component.push_back(w);
        } while (w != v);
        std::sort(component.begin(), component.end());
        components.push_back(std::move(component));
      }
      const Index done = v;
      call.pop_back();
      if (!call.empty()) {
        const auto us = static_cast<std::size_t>(call.back().first);
        low[us] = std::min(low[us], low[static_cast<std::size_t>(done)]);
      }
    }
  }
  return components;
}

/// Tarjan's algorithm (iterative, so no recursion depth limit) on "i depends on j" for the
/// entries A(i, j) that are not exactly 0 (stored zeros and the diagonal are no dependency).
/// Each component lists its indices ascending; the components come in a topological order
/// with dependencies first: if a row of component X reads a column of component Y != X, Y
/// comes before X.
/// @throws std::invalid_argument unless A is square.
std::vector<std::vector<Eigen::Index>> strongly_connected_components(const SparseMatrixCSR& A);

}  // namespace formpursuit
