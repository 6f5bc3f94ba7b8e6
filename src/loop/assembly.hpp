#pragma once
/// @file
/// Assembly helpers shared by the robust loop (closed_loop_system.cpp) and the feedforward
/// baseline (feedforward.cpp): a triplet collector and the network terms both laws share.
/// Private to the library.

#include <Eigen/Dense>
#include <Eigen/SparseCore>
#include <functional>
#include <vector>

#include "formpursuit/loop/layout.hpp"
#include "formpursuit/network/graph.hpp"
#include "formpursuit/model/scenario.hpp"

namespace formpursuit::detail {

/// Collects triplets block by block. Exact zeros are skipped, so the pattern holds only the
/// structural nonzeros of the protocol (the integrator adds the diagonal it needs).
class TripletBuilder {
 public:
  TripletBuilder(Eigen::Index rows, Eigen::Index cols) : rows_(rows), cols_(cols) {}

  void add(Eigen::Index r, Eigen::Index c, double v) {
    if (v != 0.0) triplets_.emplace_back(static_cast<int>(r), static_cast<int>(c), v);
  }
  /// scale * M at (r0, c0).
  void add_block(Eigen::Index r0, Eigen::Index c0, const Eigen::Ref<const Eigen::MatrixXd>& M, double scale = 1.0) {
    for (Eigen::Index j = 0; j < M.cols(); ++j)
      for (Eigen::Index i = 0; i < M.rows(); ++i) add(r0 + i, c0 + j, scale * M(i, j));
  }
  /// scale * I_n at (r0, c0): the "a_ij kron I3" pieces of the network terms.
  void add_identity(Eigen::Index r0, Eigen::Index c0, Eigen::Index n, double scale) {
    for (Eigen::Index i = 0; i < n; ++i) add(r0 + i, c0 + i, scale);
  }
  /// The matrix; entries that cancelled on summation are pruned.
  SparseMatrixCSR build() {
    SparseMatrixCSR M(rows_, cols_);
    M.setFromTriplets(triplets_.begin(), triplets_.end());
    M.prune(0.0);
    M.makeCompressed();
    triplets_.clear();
    triplets_.shrink_to_fit();
    return M;
  }

 private:
  Eigen::Index rows_, cols_;
  std::vector<Eigen::Triplet<double>> triplets_;
};

/// Calls f(i, j, L_ij) for every stored nonzero of the Laplacian (row i receives from j).
template <class F>
void for_each_laplacian_entry(const GraphAnalysis& graph, F&& f) {
  for (Eigen::Index outer = 0; outer < graph.L.outerSize(); ++outer)
    for (Eigen::SparseMatrix<double>::InnerIterator it(graph.L, outer); it; ++it)
      if (it.value() != 0.0) f(static_cast<std::size_t>(it.row()), static_cast<std::size_t>(it.col()), it.value());
}

/// blind[i] for drone index i.
std::vector<bool> blind_flags(const GraphAnalysis& graph, std::size_t n);

/// The estimators' network terms in physical coordinates, one pass over L's nonzeros
/// (sum_j a_ij (y_j - y_i) = -sum_j L_ij y_j): eq. 10 for every eta_i, and eq. 18 for the
/// theta_i of blind drones (y_j = rhat_j: eta_j - p_j + Pi v0 for a seer, Pi theta_j if blind).
/// Identical for the robust law and the feedforward baseline.
void add_network_terms(TripletBuilder& t, const Scenario& scenario, const GraphAnalysis& graph,
                       const Eigen::MatrixXd& F, const StateLayout& s, const std::vector<bool>& blind);

/// The output rows (p, v, u, e, eta, rhat, r0) in physical coordinates; every row but u is
/// the same for both laws, so the law writes its u_i rows through `add_input(u, row, i)`.
OutputMatrices assemble_physical_outputs(
    const Scenario& scenario, const GraphAnalysis& graph, const StateLayout& s,
    const std::function<void(TripletBuilder& u, Eigen::Index row, std::size_t i)>& add_input);

}  // namespace formpursuit::detail
