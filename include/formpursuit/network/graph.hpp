#pragma once
/// @file
/// Graph: the communication digraph's Laplacian, the blind/seer partition with L1, L2,
/// Assumptions 1-2, L1's spectrum and the consensus weights nu (model.md section 3).

#include <Eigen/Dense>
#include <functional>
#include <Eigen/SparseCore>
#include <complex>
#include <vector>

#include "formpursuit/model/scenario.hpp"

namespace formpursuit {

/// Strongly connected components of the digraph with arcs j -> i whenever a_ij > 0
/// (drone indices), in a topological order (sources first).
std::vector<std::vector<int>> strongly_connected_components(int n, const std::vector<Eigen::Triplet<double>>& arcs);

struct GraphAnalysis {
  int n{0};                          ///< number of drones
  Eigen::SparseMatrix<double> L;     ///< N x N Laplacian, index order = Scenario::drones
  std::vector<int> blind;            ///< drone indices of B (ascending)
  std::vector<int> seers;            ///< drone indices of S (ascending)
  Eigen::SparseMatrix<double> L1;    ///< L restricted to B x B
  Eigen::SparseMatrix<double> L2;    ///< L restricted to B x S
  /// Strongly connected components (drone indices, ascending in each), in a topological
  /// order: sources first.
  std::vector<std::vector<int>> components;
  bool spanning_tree{false};         ///< Assumption 1
  std::vector<std::vector<int>> source_components;  ///< ids, one list per source SCC
  bool blind_reachable{false};       ///< Assumption 2
  std::vector<int> unreachable;      ///< ids of blind drones no seer reaches
  std::vector<std::complex<double>> L_eigenvalues;   ///< from the SCC diagonal blocks
  std::vector<std::complex<double>> L1_eigenvalues;  ///< idem, sorted by real part
  double delta_L1{0.0};              ///< smallest real part of L1's eigenvalues
  double L_min_nonzero_real{0.0};    ///< smallest real part of L's nonzero eigenvalues
  Eigen::VectorXd nu;                ///< left null vector of L with nu^T 1 = 1 (needs Assumption 1)
};

/// Analyses the scenario's graph. Never throws for failed assumptions: they are reported
/// in the result (see require_assumptions).
GraphAnalysis analyze_graph(const Scenario& scenario);

/// @throws DesignError naming the source components (Assumption 1) or the unreachable
///         blind drones (Assumption 2).
void require_assumptions(const GraphAnalysis& graph);

/// The consensus modes' abscissa -mu_eta * (smallest real part of L's nonzero eigenvalues)
/// (model.md section 6); -inf when L has none (one drone: nothing to converge, and 0 * inf
/// would be NaN).
double consensus_abscissa(const GraphAnalysis& graph, double mu_eta);

/// The consensus bias eta_c* = (nu^T kron I3)(eta(0) - p(0)) = sum_i nu_i (eta_i(0) - p_i(0))
/// (model.md section 6), with eta_bar(i) = eta_i(0) - p_i(0) for drone index i; drones with
/// nu_i = 0 (not in the root component) do not contribute.
Eigen::Vector3d consensus_bias(const GraphAnalysis& graph, const std::function<Eigen::Vector3d(std::size_t)>& eta_bar);

/// eta_c* of the scenario's initial state (eta_i(0) from Scenario::eta, p_i(0) = Drone::p0).
Eigen::Vector3d consensus_bias(const GraphAnalysis& graph, const Scenario& scenario);

}  // namespace formpursuit
