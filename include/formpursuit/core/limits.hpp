#pragma once
/// @file
/// Limits: the documented bound of every count a user can ask for, in one place (the CLI's
/// checks, the scenario parser and the engines all read them from here).

namespace formpursuit {

/// The most output steps (t_end / dt) a run may ask for: every output row is stored, so more
/// would exhaust memory rather than fail cleanly.
inline constexpr double kMaxOutputSteps = 1e7;

/// The most grid points of `robust --curve-points` (each row is kept in memory until written).
inline constexpr long long kMaxCurvePoints = 10000000;

/// The most worker threads a `threads` option accepts (0 means every core).
inline constexpr unsigned kMaxThreads = 4096;

/// The most samples of `montecarlo --samples`: the summary keeps one double per sample for its
/// exact quantiles (800 MB at this bound), and a sample count this large already takes hours.
inline constexpr unsigned long long kMaxSamples = 100000000;

/// The most points of `sweep --count`: every point's value and row are kept until the run ends.
inline constexpr long long kMaxSweepPoints = 1000000;

/// The most graphs of a scenario's `switching.graphs` (each is analysed and, for a run,
/// assembled into its own closed-loop matrix).
inline constexpr long long kMaxSwitchingGraphs = 1000;

/// The most entries of `switching.schedule`.
inline constexpr long long kMaxScheduleEntries = 100000;

/// The most switching intervals one run or certificate may cover (t_end / dwell, or the
/// schedule repeated over t_end): each interval is one CVODE re-initialisation and one entry
/// of the segment list kept in memory.
inline constexpr long long kMaxSwitchingIntervals = 1000000;

}  // namespace formpursuit
