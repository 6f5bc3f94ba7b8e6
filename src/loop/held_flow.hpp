#pragma once
/// @file
/// The flow between two samples of a sampled loop, shared by the sampled integrators
/// (sampled_data.cpp) and the unreliable-links one (unreliable_links.cpp), so that "off equals
/// absent" holds bit for bit between them. Private to the library.
///
/// With the discrete states (eta_i, theta_i, z_i) held over a period, the state at kT + tau is
///   s(kT + tau) = expm(H tau) s(kT),   H = sampled_hold_generator (zero rows at held states),
/// exact to rounding. H's sparsity makes expm(H tau) block structured (each held state is its
/// own source, each drone's continuous states a small subsystem driven by them): the
/// structured propagator (ode/structured_propagator) takes it from small dense exponentials
/// instead of one dense n x n one (~10x less work on the paper loop, docs/sampled-data.md).

#include <Eigen/Dense>
#include <algorithm>
#include <cstddef>

#include "formpursuit/numerics/sparse.hpp"
#include "formpursuit/ode/integrate.hpp"
#include "formpursuit/ode/structured_propagator.hpp"

namespace formpursuit::detail {

/// out = expm(H tau) x, the blocks cached per distinct tau (taus within 1e-12 T share one:
/// the same fraction of a period up to the rounding of t - t_k). The cache is bounded: beyond
/// `cache_bytes` of blocks (256 MB unless told) it starts afresh.
class HeldFlow {
 public:
  /// @throws std::invalid_argument unless H is square.
  HeldFlow(const Eigen::MatrixXd& H, double T, double cache_bytes = 256e6)
      : propagator_(SparseMatrixCSR(H.sparseView())), T_(T), max_cached_(cache_budget(propagator_.structure(), cache_bytes)) {}

  /// out = expm(H tau) x; out must not alias x. Counts a newly computed exponential in stats.
  void apply(double tau, const Eigen::VectorXd& x, Eigen::VectorXd& out, IntegratorStatistics& stats) {
    const double same = 1e-12 * T_;
    if (propagator_.cached_steps() >= max_cached_ && !propagator_.cached(tau, same)) propagator_.clear();
    if (propagator_.select(tau, same)) ++stats.expm_evaluations;
    propagator_.apply(x, out);
  }
  /// Forgets every cached tau (a new run).
  void clear() { propagator_.clear(); }
  /// The number of taus whose blocks are kept.
  std::size_t cached_taus() const { return propagator_.cached_steps(); }

 private:
  /// Taus that fit in `bytes` (at least one): a step's blocks hold about sum over subsystems
  /// of |W| (|Src(W)| + |W|) doubles, plus the sources' squares.
  static std::size_t cache_budget(const PropagatorStructure& s, double bytes) {
    double doubles = 0.0;
    for (const auto& w : s.subsystems)
      doubles += static_cast<double>(w.states.size()) * static_cast<double>(w.inputs.size() + w.states.size());
    for (std::size_t c : s.sources) doubles += static_cast<double>(s.components[c].size() * s.components[c].size());
    const double per_step = 8.0 * std::max(doubles, 1.0);
    return static_cast<std::size_t>(std::max(1.0, bytes / per_step));
  }

  StructuredPropagator propagator_;
  double T_;
  std::size_t max_cached_;
};

}  // namespace formpursuit::detail
