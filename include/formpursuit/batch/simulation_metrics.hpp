#pragma once
/// @file
/// Simulation metrics: the time-domain columns a sweep or Monte-Carlo row gains with
/// `--simulate` (a metrics-only run of the scenario's own `simulation` block).

#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "formpursuit/certify/robustness.hpp"
#include "formpursuit/model/scenario.hpp"
#include "formpursuit/run/run_metrics.hpp"

namespace formpursuit {

/// What `--simulate` adds to a sweep or Monte-Carlo row (the contract's definitions).
struct SimulationMetrics {
  double final_error{0.0};    ///< max|e| at t_end (m)
  double settling_time{0.0};  ///< s; +inf if max|e| never stays below 1 % of its t = 0 value
  double peak_u{0.0};         ///< max over time and drones of ||u_i||_inf
  RunMetrics run;             ///< converged, rms_error (run/run_metrics.hpp)
  bool rejected{false};       ///< the design check refused the point: every column nan
  bool interrupted{false};    ///< `cancelled` stopped the run: the metrics are meaningless

  /// The CSV columns of `--simulate`, in order: final_error, settling_time, peak_u, then
  /// RunMetrics's (kRunMetricNames); all nan when rejected.
  std::vector<double> values() const;
  /// ",final_error,settling_time,peak_u,converged,rms_error,saturated_fraction": the header's part.
  static std::string header();
  /// The number of values().
  static std::size_t columns();
  /// The inverse of values() (a resumed row): columns() numbers; converged nan = rejected.
  static SimulationMetrics from_values(const double* values);
};

/// Simulates `scenario` with its own `simulation` block (no CSV), under the sampled-data law
/// when `sample_period` is given. A parameter value the simulator's design check rejects
/// (e.g. mu_theta with an unstable theta-error matrix, a DesignError) gives nan metrics: it is
/// a finding of the sweep, like `stable` = 0. `force` (the batch's `--force`) simulates a point
/// whose design is not certified instead (SimulationOptions::force); other DesignErrors still
/// give nan metrics.
/// @throws NumericalError if the integrator fails.
SimulationMetrics simulation_metrics(const Scenario& scenario, const std::function<bool()>& cancelled = {},
                                     std::optional<double> sample_period = {}, bool force = false);

/// The same metrics for a variant of `model`'s scenario (other w_i, mu_eta, mu_theta: a
/// Monte-Carlo sample or a sweep point), reusing the model's graph facts and design instead of
/// computing them again (certify_network's overload); bit-identical to the call above.
SimulationMetrics simulation_metrics(const Scenario& scenario, const NetworkModel& model,
                                     const std::function<bool()>& cancelled = {},
                                     std::optional<double> sample_period = {}, bool force = false);

/// `sweep --simulate` and `montecarlo --simulate` of a base design (`model`'s scenario as
/// given) that is not certified would give every point nan metrics (or the metrics of a design
/// nothing vouches for): like `simulate`, they refuse it unless `force`. Certifies the base
/// scenario once (certify_network on the model's graph and design).
/// Without `simulate` nothing is checked.
/// @throws UsageError "--force applies only with --simulate" for force without simulate;
///         DesignError "the nominal design is not certified: N checks fail: ... (`command`
///         --simulate refuses to simulate it; --force simulates it anyway)" unless force or
///         the base design is certified.
void require_certified_base(const NetworkModel& model, bool simulate, bool force, const std::string& command);

}  // namespace formpursuit
