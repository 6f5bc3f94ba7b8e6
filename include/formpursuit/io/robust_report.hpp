#pragma once
/// @file
/// Robust report (io): `robust`'s text summary and its two CSV exports (docs/robustness.md).

#include <functional>
#include <ostream>
#include <string>

#include "formpursuit/run/robust.hpp"

namespace formpursuit {

/// The per-drone summary: crossings, intervals with margins, where the scenario's w_i lies.
void write_robust_text(std::ostream& out, const Scenario& scenario, const RobustAnalysis& analysis);

/// `drone,w_lo,w_hi,margin,w_at_margin`, one row per interval, numbers round-trip exact.
std::string robust_intervals_csv(const Scenario& scenario, const RobustAnalysis& analysis);

/// @throws UsageError unless 2 <= points <= kMaxCurvePoints (the `--curve-points` bound).
void check_curve_points(long long points);

/// `w,abscissa_<id>...` on `points` equally spaced w from the search range's lo to hi (both
/// included), numbers round-trip exact.
/// @throws UsageError unless 2 <= points <= kMaxCurvePoints.
std::string abscissa_curve_csv(const Scenario& scenario, const RobustAnalysis& analysis, long long points);

/// The same, reporting progress(rows done, points) as it goes (an empty function: nothing).
std::string abscissa_curve_csv(const Scenario& scenario, const RobustAnalysis& analysis, long long points,
                               const std::function<void(double, double)>& progress);

}  // namespace formpursuit
