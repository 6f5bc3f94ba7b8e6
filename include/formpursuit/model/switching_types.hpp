#pragma once
/// @file
/// The types of a scenario's `switching` block (model.md section 10), apart from the
/// functions of model/switching.hpp that need the whole Scenario: the scenario parser
/// (model/scenario.cpp) builds them without depending on that component.
/// `Edge` is model/scenario.hpp's; it is complete wherever these types are used.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace formpursuit {

struct Edge;  // model/scenario.hpp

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

}  // namespace formpursuit
