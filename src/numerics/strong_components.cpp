#include "formpursuit/numerics/strong_components.hpp"

#include <algorithm>
#include <stdexcept>
#include <utility>

namespace formpursuit {

using Eigen::Index;

std::vector<std::vector<Index>> strongly_connected_components(const SparseMatrixCSR& matrix) {
  if (matrix.rows() != matrix.cols()) throw std::invalid_argument("strongly_connected_components: A must be square");
  // The walk reads the compressed arrays (outer[v + 1] ends row v).
  SparseMatrixCSR compressed;
  if (!matrix.isCompressed()) {
    compressed = matrix;
    compressed.makeCompressed();
  }
  const SparseMatrixCSR& A = matrix.isCompressed() ? matrix : compressed;
  const Index n = A.rows();
  const int* outer = A.outerIndexPtr();
  const int* inner = A.innerIndexPtr();
  const double* value = A.valuePtr();
  std::vector<Index> index(static_cast<std::size_t>(n), -1), low(static_cast<std::size_t>(n), 0);
  std::vector<char> on_stack(static_cast<std::size_t>(n), 0);
  std::vector<Index> stack;
  std::vector<std::pair<Index, int>> call;  // (node, next position in its row)
  std::vector<std::vector<Index>> components;
  Index counter = 0;
  for (Index root = 0; root < n; ++root) {
    if (index[static_cast<std::size_t>(root)] >= 0) continue;
    call.emplace_back(root, outer[root]);
    index[static_cast<std::size_t>(root)] = low[static_cast<std::size_t>(root)] = counter++;
    stack.push_back(root);
    on_stack[static_cast<std::size_t>(root)] = 1;
    while (!call.empty()) {
      auto& [v, pos] = call.back();
      const auto vs = static_cast<std::size_t>(v);
      bool descended = false;
      while (pos < outer[v + 1]) {
        const int p = pos++;
        const Index w = inner[p];
        if (w == v || value[p] == 0.0) continue;
        const auto ws = static_cast<std::size_t>(w);
        if (index[ws] < 0) {
          index[ws] = low[ws] = counter++;
          stack.push_back(w);
          on_stack[ws] = 1;
          call.emplace_back(w, outer[w]);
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

}  // namespace formpursuit
