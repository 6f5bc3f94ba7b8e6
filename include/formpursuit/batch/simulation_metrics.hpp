#pragma once
/// @file
/// Simulation metrics: the time-domain columns a sweep or Monte-Carlo row gains with
/// `--simulate` (a metrics-only run of the scenario's own `simulation` block).

#include <functional>
#include <optional>

#include "formpursuit/certify/robustness.hpp"
#include "formpursuit/model/scenario.hpp"

namespace formpursuit {

/// What `--simulate` adds to a sweep or Monte-Carlo row (the contract's definitions).
struct SimulationMetrics {
  double final_error{0.0};    ///< max|e| at t_end (m)
  double settling_time{0.0};  ///< s; +inf if max|e| never stays below 1 % of its t = 0 value
  double peak_u{0.0};         ///< max over time and drones of ||u_i||_inf
  /// Share of output times with some axis at its actuator limit (0 without limits; model.md
  /// section 12, loop/saturation.hpp).
  double saturated_fraction{0.0};
  bool interrupted{false};    ///< `cancelled` stopped the run: the metrics are meaningless
};

/// Simulates `scenario` with its own `simulation` block (no CSV), under the sampled-data law
/// when `sample_period` is given. A parameter value the simulator's design check rejects
/// (e.g. mu_theta with an unstable theta-error matrix, a DesignError) gives nan metrics: it is
/// a finding of the sweep, like `stable` = 0.
/// @throws NumericalError if the integrator fails.
SimulationMetrics simulation_metrics(const Scenario& scenario, const std::function<bool()>& cancelled = {},
                                     std::optional<double> sample_period = {});

/// The same metrics for a variant of `model`'s scenario (other w_i, mu_eta, mu_theta: a
/// Monte-Carlo sample or a sweep point), reusing the model's graph facts and design instead of
/// computing them again (certify_network's overload); bit-identical to the call above.
SimulationMetrics simulation_metrics(const Scenario& scenario, const NetworkModel& model,
                                     const std::function<bool()>& cancelled = {},
                                     std::optional<double> sample_period = {});

}  // namespace formpursuit
