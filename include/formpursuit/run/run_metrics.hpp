#pragma once
/// @file
/// Run metrics: the time-domain figures of one run that extensions.md section 4 names beyond
/// max|e| final / peak, settling time and peak |u| (those stay in the summary's tracker), computed
/// from the output rows in one place. A new metric is one field of RunMetrics, one line in
/// RunMetricsAccumulator (add / finish) and one entry of kRunMetricNames / values(): the summary,
/// the Python dict and the sweep and Monte-Carlo CSV columns read them from here.
///
/// Definitions (max|e|(t) = max_i ||e_i(t)||_inf at an output time):
///   converged = 1 iff the run reached t_end (not diverged, not interrupted) and
///               max|e|(t_end) <= 1 % of max|e|(0)  (model.md section 11: the settling threshold);
///   rms_error = sqrt( mean over the last half of the output times of max|e|(t_k)^2 ), the rows
///               k = floor(n / 2), ..., n - 1 of the n planned output times (+inf if the run
///               stopped before t_end);
///   saturated_fraction = the share of the output times at which some axis's commanded
///               |u_ia| >= u_max_i (model.md section 12, loop/saturation.hpp's SaturationTracker,
///               set by the run from its tracker); 0 without actuator limits.

#include <array>
#include <cstddef>
#include <string_view>

#include "formpursuit/loop/layout.hpp"

namespace formpursuit {

struct RunMetrics {
  bool converged{false};
  double rms_error{0.0};           ///< m
  double saturated_fraction{0.0};  ///< in [0, 1]; 0 without actuator limits

  /// The CSV column values, in kRunMetricNames order (converged as 1 / 0).
  std::array<double, 3> values() const { return {converged ? 1.0 : 0.0, rms_error, saturated_fraction}; }
};

/// The column names of RunMetrics::values() (sweep and montecarlo --simulate, after peak_u).
inline constexpr std::array<std::string_view, 3> kRunMetricNames{"converged", "rms_error", "saturated_fraction"};

/// Collects RunMetrics from the output rows of a run with `planned` output times.
class RunMetricsAccumulator {
 public:
  explicit RunMetricsAccumulator(std::size_t planned) : planned_(planned) {}
  /// Output row k (0-based) with its outputs.
  void add(std::size_t k, const Outputs& out);
  /// The metrics; `complete` = the run reached its last output time (not diverged or interrupted).
  RunMetrics finish(bool complete) const;

 private:
  std::size_t planned_;
  double e0_{0.0}, last_{0.0};
  double sum_sq_{0.0};
  std::size_t in_half_{0}, rows_{0};
};

}  // namespace formpursuit
