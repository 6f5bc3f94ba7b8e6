#pragma once
/// @file
/// Generate: deterministic large scenarios for scaling studies (`formpursuit generate`).
///
/// Every drone circles its own offset point (Phi = [[0,0,-om],[0,0,0],[om,0,0]], phi = I,
/// om = 0.5 as in the paper), so all drones share one minimal polynomial and the paper's
/// global design block (18 controller and 6 observer poles, target order 1) applies.
/// The graph is local (GeneratedGraph). By default it is acyclic: every edge goes from a lower
/// id to a higher one and every drone i > 1 has an in-neighbour, so drone 1 (a seer) is the
/// only source component (Assumption 1), every drone is reached from it (Assumption 2), and
/// L, L1 are lower triangular with real eigenvalues equal to the in-degrees. With
/// `undirected` every link is two-way: the swarm is one strongly connected component and L
/// is symmetric (real spectrum, computed densely: the costly case, docs/performance.md).

#include <array>
#include <cstdint>
#include <string>

#include "formpursuit/core/enum_names.hpp"
#include "formpursuit/core/rng.hpp"
#include "formpursuit/model/scenario.hpp"

namespace formpursuit {

/// The communication graph of a generated swarm. Both are local and rooted at drone 1, and
/// acyclic unless GenerateOptions::undirected adds every reverse link; they differ in depth
/// (the longest chain of hops from drone 1), which sets how
/// long the estimators' cascade takes to settle (docs/performance.md, "Which graphs scale").
enum class GeneratedGraph {
  /// Drone i > 1 hears i - 1 and 1-2 random drones among i - window .. i - 2: depth >= (N - 1) / window.
  window,
  /// Drones on a c x c x c lattice (c = ceil(N^(1/3)), ids in x-fastest order, 10 m apart);
  /// each hears its lower neighbour along x, y and z (in-degree <= min(3, max_in_degree)),
  /// and its formation offset is its lattice point (centred): depth <= 3 (c - 1).
  lattice,
};

inline constexpr std::array<EnumName<GeneratedGraph>, 2> kGeneratedGraphNames{
    {{GeneratedGraph::window, "window"}, {GeneratedGraph::lattice, "lattice"}}};
constexpr const auto& enum_table(GeneratedGraph) { return kGeneratedGraphNames; }

/// "window" / "lattice".
const char* to_string(GeneratedGraph graph);

/// The largest swarm `generate` writes (about 400 MB of scenario text).
inline constexpr int kMaxGeneratedDrones = 1000000;

/// Parameters of a generated scenario.
struct GenerateOptions {
  int drones{0};             ///< 1 <= N <= kMaxGeneratedDrones
  int seers{1};              ///< 1 <= S <= N, at evenly spaced ids, id 1 first
  std::uint64_t seed{1};
  int window{5};             ///< in-neighbours of i are drawn from ids i - window .. i - 1
  int max_in_degree{3};      ///< in-degree bound (>= 1)
  double w_fraction{0.2};    ///< |w_i| <= w_fraction * k_i*
  GeneratedGraph graph{GeneratedGraph::window};
  bool undirected{false};    ///< every arc j -> i also as i -> j (same weight 1)
};

/// The scenario JSON text (the format of docs/scenario-format.md), one drone per line.
/// Same options, same bytes.
/// @throws UsageError unless 1 <= N <= kMaxGeneratedDrones, 1 <= S <= N, window >= 1 and
///         max_in_degree >= 1.
std::string generate_scenario_text(const GenerateOptions& options);

/// parse_scenario(generate_scenario_text(options)).
Scenario generate_scenario(const GenerateOptions& options);

}  // namespace formpursuit
