#include "formpursuit/network/graph.hpp"

#include <lapacke.h>

#include <Eigen/Eigenvalues>
#include <Eigen/SparseLU>
#include <algorithm>
#include <functional>
#include <limits>
#include <sstream>
#include <string>

#include "formpursuit/core/errors.hpp"
#include "formpursuit/numerics/strong_components.hpp"

namespace formpursuit {
namespace {

using Triplets = std::vector<Eigen::Triplet<double>>;

// Adjacency lists of the arcs j -> i (information flows from j to i when a_ij > 0).
std::vector<std::vector<int>> successors(int n, const Triplets& arcs) {
  std::vector<std::vector<int>> out(static_cast<std::size_t>(n));
  for (const auto& t : arcs) out[static_cast<std::size_t>(t.col())].push_back(t.row());
  return out;
}

/// The successor lists as the graph of numerics' Tarjan.
struct SuccessorArcs {
  const std::vector<std::vector<int>>& succ;
  std::size_t degree(Eigen::Index v) const { return succ[static_cast<std::size_t>(v)].size(); }
  Eigen::Index target(Eigen::Index v, Eigen::Index k) const {
    return succ[static_cast<std::size_t>(v)][static_cast<std::size_t>(k)];
  }
};

// Tarjan (numerics/strong_components) on the successor lists, in their order; it emits sinks
// first: reversed, sources first.
std::vector<std::vector<int>> tarjan(int n, const std::vector<std::vector<int>>& succ) {
  const auto emitted = tarjan_components(n, SuccessorArcs{succ});
  std::vector<std::vector<int>> components;
  components.reserve(emitted.size());
  for (auto c = emitted.rbegin(); c != emitted.rend(); ++c) components.emplace_back(c->begin(), c->end());
  return components;
}

/// `local`: M.rows() entries, all -1 on entry and again on return (one workspace for all the
/// blocks: a fresh one per block made block_spectrum quadratic in N, the acyclic graphs having
/// one component per drone; 2 x 10^12 bytes cleared at N = 10^6, docs/performance.md section 15).
Eigen::MatrixXd dense_block(const Eigen::SparseMatrix<double>& M, const std::vector<int>& idx, std::vector<int>& local) {
  for (std::size_t k = 0; k < idx.size(); ++k) local[static_cast<std::size_t>(idx[k])] = static_cast<int>(k);
  const auto n = static_cast<Eigen::Index>(idx.size());
  Eigen::MatrixXd block = Eigen::MatrixXd::Zero(n, n);
  for (int j : idx) {
    for (Eigen::SparseMatrix<double>::InnerIterator it(M, j); it; ++it) {
      const int r = local[static_cast<std::size_t>(it.row())];
      if (r >= 0) block(r, local[static_cast<std::size_t>(j)]) = it.value();
    }
  }
  for (int i : idx) local[static_cast<std::size_t>(i)] = -1;
  return block;
}

// Eigenvalues of one dense SCC block. A symmetric block (undirected links of equal weight,
// the common case in swarms) takes the symmetric tridiagonal QR: real eigenvalues and about
// 70x faster than a general solver at n = 1000. Others go to LAPACK's dgeev, whose
// multishift QR with aggressive early deflation is about 8x faster than Eigen's
// double-shift QR on a 1024-drone block (docs/performance.md, section 10).
// Exact symmetry, without the n x n temporary of block == block.transpose() (800 MB at n = 10^4).
bool is_symmetric(const Eigen::MatrixXd& M) {
  for (Eigen::Index j = 0; j < M.cols(); ++j)
    for (Eigen::Index i = j + 1; i < M.rows(); ++i)
      if (M(i, j) != M(j, i)) return false;
  return true;
}

void append_block_eigenvalues(const Eigen::MatrixXd& block, std::vector<std::complex<double>>& eig) {
  const Eigen::Index n = block.rows();
  if (n == 1) {
    eig.emplace_back(block(0, 0), 0.0);
    return;
  }
  if (is_symmetric(block)) {
    const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> solver(block, Eigen::EigenvaluesOnly);
    if (solver.info() != Eigen::Success)
      throw NumericalError("graph spectrum: the symmetric eigenvalue iteration did not converge on a " +
                           std::to_string(n) + "-drone component");
    for (Eigen::Index k = 0; k < n; ++k) eig.emplace_back(solver.eigenvalues()(k), 0.0);
    return;
  }
  Eigen::MatrixXd a = block;  // dgeev overwrites its input
  std::vector<double> re(static_cast<std::size_t>(n)), im(static_cast<std::size_t>(n));
  const auto ln = static_cast<lapack_int>(n);
  const lapack_int info =
      LAPACKE_dgeev(LAPACK_COL_MAJOR, 'N', 'N', ln, a.data(), ln, re.data(), im.data(), nullptr, 1, nullptr, 1);
  if (info != 0)
    throw NumericalError("graph spectrum: LAPACKE_dgeev failed (info " + std::to_string(info) + ") on a " +
                         std::to_string(n) + "-drone component");
  for (std::size_t k = 0; k < re.size(); ++k) eig.emplace_back(re[k], im[k]);
}

// Spectrum of a square sparse matrix from the dense diagonal blocks of its strongly
// connected components: after a topological permutation the matrix is block triangular.
std::vector<std::complex<double>> block_spectrum(const Eigen::SparseMatrix<double>& M,
                                                 const std::vector<std::vector<int>>& components) {
  std::vector<std::complex<double>> eig;
  std::vector<int> local(static_cast<std::size_t>(M.rows()), -1);
  for (const auto& component : components) append_block_eigenvalues(dense_block(M, component, local), eig);
  std::sort(eig.begin(), eig.end(), [](auto a, auto b) {
    return a.real() != b.real() ? a.real() < b.real() : a.imag() < b.imag();
  });
  return eig;
}

// The strongly connected components of a square matrix's off-diagonal pattern.
std::vector<std::vector<int>> pattern_components(const Eigen::SparseMatrix<double>& M) {
  Triplets arcs;
  for (int j = 0; j < M.outerSize(); ++j)
    for (Eigen::SparseMatrix<double>::InnerIterator it(M, j); it; ++it)
      if (it.row() != j && it.value() != 0.0) arcs.emplace_back(static_cast<int>(it.row()), j, it.value());
  return tarjan(static_cast<int>(M.rows()), successors(static_cast<int>(M.rows()), arcs));
}

Eigen::SparseMatrix<double> submatrix(const Eigen::SparseMatrix<double>& M, const std::vector<int>& rows,
                                      const std::vector<int>& cols) {
  std::vector<int> rmap(static_cast<std::size_t>(M.rows()), -1), cmap(static_cast<std::size_t>(M.cols()), -1);
  for (std::size_t k = 0; k < rows.size(); ++k) rmap[static_cast<std::size_t>(rows[k])] = static_cast<int>(k);
  for (std::size_t k = 0; k < cols.size(); ++k) cmap[static_cast<std::size_t>(cols[k])] = static_cast<int>(k);
  Triplets t;
  for (int j = 0; j < M.outerSize(); ++j) {
    if (cmap[static_cast<std::size_t>(j)] < 0) continue;
    for (Eigen::SparseMatrix<double>::InnerIterator it(M, j); it; ++it) {
      const int r = rmap[static_cast<std::size_t>(it.row())];
      if (r >= 0) t.emplace_back(r, cmap[static_cast<std::size_t>(j)], it.value());
    }
  }
  Eigen::SparseMatrix<double> S(static_cast<Eigen::Index>(rows.size()), static_cast<Eigen::Index>(cols.size()));
  S.setFromTriplets(t.begin(), t.end());
  return S;
}

// Source components of the condensation: SCCs with no arc entering from outside.
std::vector<std::vector<int>> source_components(const std::vector<std::vector<int>>& sccs, const Triplets& arcs,
                                                int n) {
  std::vector<int> component_of(static_cast<std::size_t>(n), -1);
  for (std::size_t c = 0; c < sccs.size(); ++c)
    for (int v : sccs[c]) component_of[static_cast<std::size_t>(v)] = static_cast<int>(c);
  std::vector<char> entered(sccs.size(), 0);
  for (const auto& t : arcs) {
    const int from = component_of[static_cast<std::size_t>(t.col())];
    const int to = component_of[static_cast<std::size_t>(t.row())];
    if (from != to) entered[static_cast<std::size_t>(to)] = 1;
  }
  std::vector<std::vector<int>> sources;
  for (std::size_t c = 0; c < sccs.size(); ++c)
    if (!entered[c]) sources.push_back(sccs[c]);
  return sources;
}

// Blind drones that no seer reaches along the arcs.
std::vector<int> unreachable_blind(int n, const std::vector<std::vector<int>>& succ, const std::vector<int>& seers,
                                   const std::vector<int>& blind) {
  std::vector<char> seen(static_cast<std::size_t>(n), 0);
  std::vector<int> frontier = seers;
  for (int s : seers) seen[static_cast<std::size_t>(s)] = 1;
  while (!frontier.empty()) {
    const int v = frontier.back();
    frontier.pop_back();
    for (int w : succ[static_cast<std::size_t>(v)])
      if (!seen[static_cast<std::size_t>(w)]) {
        seen[static_cast<std::size_t>(w)] = 1;
        frontier.push_back(w);
      }
  }
  std::vector<int> out;
  for (int b : blind)
    if (!seen[static_cast<std::size_t>(b)]) out.push_back(b);
  return out;
}

// nu: the left null vector of L normalised to nu^T 1 = 1. It is supported on the unique
// source component S, whose rows of L involve only its own drones. L_S is an irreducible
// singular M-matrix of rank |S| - 1, so every proper principal submatrix is nonsingular:
// fixing nu's last entry to 1 leaves a sparse nonsingular system, solved by sparse LU in
// O(fill) instead of a dense kernel (a swarm with undirected links is one big component).
Eigen::VectorXd consensus_weights(const Eigen::SparseMatrix<double>& L, const std::vector<int>& source) {
  Eigen::VectorXd nu = Eigen::VectorXd::Zero(L.rows());
  const auto m = static_cast<Eigen::Index>(source.size());
  Eigen::VectorXd v = Eigen::VectorXd::Ones(m);
  if (m > 1) {
    const Eigen::SparseMatrix<double> Lt = submatrix(L, source, source).transpose();
    const Eigen::SparseMatrix<double> A = Lt.topLeftCorner(m - 1, m - 1);
    const Eigen::VectorXd b = -Lt.col(m - 1).head(m - 1);
    Eigen::SparseLU<Eigen::SparseMatrix<double>> lu;
    lu.compute(A);
    if (lu.info() != Eigen::Success)
      throw NumericalError("consensus weights: the source component's reduced Laplacian is singular (" +
                           lu.lastErrorMessage() + ")");
    v.head(m - 1) = lu.solve(b);
  }
  v /= v.sum();
  for (std::size_t k = 0; k < source.size(); ++k) nu(source[k]) = v(static_cast<Eigen::Index>(k));
  return nu;
}

std::vector<int> to_ids(const Scenario& s, const std::vector<int>& indices) {
  std::vector<int> ids;
  for (int i : indices) ids.push_back(s.drones[static_cast<std::size_t>(i)].id);
  return ids;
}

}  // namespace

std::vector<std::vector<int>> strongly_connected_components(int n, const std::vector<Eigen::Triplet<double>>& arcs) {
  return tarjan(n, successors(n, arcs));
}

GraphAnalysis analyze_graph(const Scenario& scenario) {
  GraphAnalysis g;
  g.n = static_cast<int>(scenario.drones.size());
  Triplets arcs;  // (row = to, col = from, a_{to,from})
  for (const auto& e : scenario.edges) arcs.emplace_back(scenario.index_of(e.to), scenario.index_of(e.from), e.weight);
  Triplets lap;
  for (const auto& t : arcs) {
    lap.emplace_back(t.row(), t.col(), -t.value());
    lap.emplace_back(t.row(), t.row(), t.value());
  }
  for (int i = 0; i < g.n; ++i) lap.emplace_back(i, i, 0.0);  // explicit diagonal
  g.L.resize(g.n, g.n);
  g.L.setFromTriplets(lap.begin(), lap.end());

  for (int i = 0; i < g.n; ++i) (scenario.drones[static_cast<std::size_t>(i)].sees_target ? g.seers : g.blind).push_back(i);
  g.L1 = submatrix(g.L, g.blind, g.blind);
  g.L2 = submatrix(g.L, g.blind, g.seers);

  const auto succ = successors(g.n, arcs);
  g.components = tarjan(g.n, succ);
  const auto sources = source_components(g.components, arcs, g.n);
  for (const auto& c : sources) g.source_components.push_back(to_ids(scenario, c));
  std::sort(g.source_components.begin(), g.source_components.end());  // by smallest id: stable output
  g.spanning_tree = sources.size() == 1;
  g.unreachable = to_ids(scenario, unreachable_blind(g.n, succ, g.seers, g.blind));
  g.blind_reachable = g.unreachable.empty();

  g.L_eigenvalues = block_spectrum(g.L, g.components);  // L's off-diagonal pattern is the graph's
  g.L1_eigenvalues = block_spectrum(g.L1, pattern_components(g.L1));
  g.delta_L1 = g.L1_eigenvalues.empty() ? std::numeric_limits<double>::infinity() : g.L1_eigenvalues.front().real();
  if (g.spanning_tree) {
    // Exactly one eigenvalue of L is zero (the source component's); skip the one of least modulus.
    auto eig = g.L_eigenvalues;
    const auto zero = std::min_element(eig.begin(), eig.end(), [](auto a, auto b) { return std::abs(a) < std::abs(b); });
    eig.erase(zero);
    g.L_min_nonzero_real = std::numeric_limits<double>::infinity();
    for (const auto& l : eig) g.L_min_nonzero_real = std::min(g.L_min_nonzero_real, l.real());
    g.nu = consensus_weights(g.L, sources.front());
  }
  return g;
}

void require_assumptions(const GraphAnalysis& graph) {
  auto list = [](const std::vector<int>& ids) {
    std::ostringstream os;
    for (std::size_t k = 0; k < ids.size(); ++k) os << (k ? ", " : "") << ids[k];
    return os.str();
  };
  if (!graph.spanning_tree) {
    std::ostringstream os;
    os << "Assumption 1 fails: the communication graph has no spanning tree; its condensation has "
       << graph.source_components.size() << " source components:";
    for (const auto& c : graph.source_components) os << " {" << list(c) << "}";
    os << " (add edges so that a single component reaches every drone)";
    throw DesignError(os.str());
  }
  if (!graph.blind_reachable)
    throw DesignError("Assumption 2 fails: blind drones " + list(graph.unreachable) +
                      " are not reachable from any seer (add an edge path from a seer to each)");
}

double consensus_abscissa(const GraphAnalysis& graph, double mu_eta) {
  if (!std::isfinite(graph.L_min_nonzero_real)) return -std::numeric_limits<double>::infinity();
  return -mu_eta * graph.L_min_nonzero_real;
}

Eigen::Vector3d consensus_bias(const GraphAnalysis& graph, const std::function<Eigen::Vector3d(std::size_t)>& eta_bar) {
  Eigen::Vector3d bias = Eigen::Vector3d::Zero();
  for (Eigen::Index i = 0; i < graph.nu.size(); ++i) {
    const double nu = graph.nu(i);
    if (nu != 0.0) bias += nu * eta_bar(static_cast<std::size_t>(i));
  }
  return bias;
}

Eigen::Vector3d consensus_bias(const GraphAnalysis& graph, const Scenario& scenario) {
  return consensus_bias(graph, [&](std::size_t i) -> Eigen::Vector3d {
    return scenario.eta.value(i, 3) - scenario.drones[i].p0;
  });
}

}  // namespace formpursuit
