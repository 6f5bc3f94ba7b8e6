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

namespace formpursuit {

/// One named graph of `switching.graphs`.
struct SwitchingGraph {
  std::string name;
  std::vector<Edge> edges;
};

/// One entry of `switching.schedule`: from time t on, the graph of index `graph`.
struct ScheduleEntry {
  double t{0.0};
  std::size_t graph{0};
};

/// `switching.random`: a new graph every `dwell` seconds, drawn from `seed`.
struct RandomDwell {
  double dwell{0.0};
  std::uint64_t seed{0};
};

/// One interval of constant topology: [start, end) with graph `graph` (end = +inf for the
/// last graph of a schedule without period).
struct SwitchingSegment {
  double start{0.0};
  double end{0.0};
  std::size_t graph{0};
};

/// One interval of a periodic signal's period: the graph and its duration D_k.
struct PeriodInterval {
  std::size_t graph{0};
  double duration{0.0};
};

struct Switching {
  std::vector<SwitchingGraph> graphs;   ///< names unique, edges as the top-level `edges`
  std::vector<ScheduleEntry> schedule;  ///< explicit signal (empty when random)
  std::optional<double> period;         ///< explicit signal repeated (period > last t)
  std::optional<RandomDwell> random;    ///< random dwell signal (instead of schedule/period)
  /// Index of the graph equal to the file's top-level `edges` (the graph of the commands that
  /// need one static graph); none when `edges` was omitted.
  std::optional<std::size_t> static_graph;

  bool periodic() const { return period.has_value(); }
  bool is_random() const { return random.has_value(); }
  /// sigma(t), the 0-based graph index at time t >= 0 (right-continuous).
  std::size_t graph_at(double t) const;
  /// The intervals of constant topology covering [0, t_end], consecutive intervals of the
  /// same graph merged (a "switch" to the graph already active is none), the last one
  /// ending at or after t_end (+inf when the signal never switches again). Interval starts
  /// are computed without accumulation: c P + t_k (periodic), k tau (random).
  /// @throws UsageError if more than kMaxSwitchingIntervals intervals would be needed.
  std::vector<SwitchingSegment> segments(double t_end) const;
  /// A periodic signal's period as (graph, duration) in time order (t_{k+1} - t_k, the last
  /// P - t_last), consecutive equal graphs merged (and the last with the first when they
  /// agree is NOT merged: the period starts at t = 0). Empty unless periodic().
  std::vector<PeriodInterval> period_intervals() const;
  /// The graph indices that occur: the schedule's (in order of first use) or, random, all.
  std::vector<std::size_t> used_graphs() const;
  /// One line: "periodic schedule a@0, b@2.5, period 5 s" / "schedule ..." / "random dwell
  /// 0.5 s, seed 1, 3 graphs".
  std::string describe() const;
};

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
