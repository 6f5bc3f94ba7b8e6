#pragma once
/// @file
/// Switching topologies (model.md section 10): several graphs on the same drones and a
/// piecewise-constant, right-continuous switching signal sigma(t) choosing one of them.
///
/// Three kinds of signal:
///   - an explicit schedule (t_k, g_k), t_0 = 0 < t_1 < ... : sigma(t) = g_k on [t_k, t_{k+1}),
///     the last graph holding for ever;
///   - the same schedule repeated with a period P > t_last: sigma(t + P) = sigma(t);
///   - random dwell tau with a seed: on [k tau, (k + 1) tau) the graph of 0-based index
///     g_k = floor(u_k M), u_k = U(seed, k, 0, 0) = counter_uniform(seed, k, 0, 0) (core/rng.hpp:
///     ((H(H(H(seed) ^ k) ^ (0 * 0xd1b54a32d192ed03 + 0)) >> 11) + 0.5) 2^-53, H = SplitMix64).
/// The seer set does not switch; the drones' local loops do not depend on the graph.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "formpursuit/model/scenario.hpp"
#include "formpursuit/model/switching_types.hpp"

namespace formpursuit {

/// g_k = floor(u_k M) with u_k = counter_uniform(seed, k, 0, 0), clamped to M - 1 (u < 1 always,
/// but u M may round up to M for huge M).
std::size_t random_graph_index(std::uint64_t seed, std::uint64_t k, std::size_t graphs);

/// A copy of the scenario on one fixed graph: `edges` replaced, the switching block dropped
/// (the form every static stage, analyze_graph and the loop assembly, reads).
Scenario scenario_with_edges(const Scenario& scenario, std::vector<Edge> edges);

/// The scenario on graph `g` of its switching block.
Scenario scenario_on_graph(const Scenario& scenario, std::size_t g);

/// The union of the edge sets of `graphs` (indices), each pair (from, to) once with the
/// largest weight it has in them; in order of first occurrence.
std::vector<Edge> union_edges(const Switching& switching, const std::vector<std::size_t>& graphs);

/// The reference graph of a switching scenario, on which analyze's static report and a
/// switched run's static certificate (design, per-drone checks) are computed (the top-level
/// `edges` is the graph of the commands that need one static graph, not this): the time
/// average of the signal, a_ij = sum_k (D_k / P) a_ij(g_k) for a periodic schedule (the fast-switching
/// limit: as P -> 0 the switched loop tends to the averaged one), the last graph of a
/// schedule without period (it holds for ever), the mean of the graphs for random dwell
/// (each is drawn with probability 1/M).
std::vector<Edge> reference_edges(const Scenario& scenario);

/// The scenario itself without switching; scenario_with_edges(reference_edges) with it.
Scenario reference_scenario(const Scenario& scenario);

/// @throws ScenarioError at path "edges" naming `command` when the scenario switches and the
///         file gave no top-level `edges` (a command that needs one static graph).
void require_static_graph(const Scenario& scenario, const std::string& command);

}  // namespace formpursuit
