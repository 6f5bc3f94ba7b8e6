#include "formpursuit/batch/simulation_metrics.hpp"

#include <limits>

#include "formpursuit/core/errors.hpp"
#include "formpursuit/run/simulation.hpp"

namespace formpursuit {
namespace {

SimulationOptions metrics_options(const Scenario& scenario, const std::function<bool()>& cancelled,
                                  std::optional<double> sample_period) {
  SimulationOptions options = SimulationOptions::from_settings(scenario.simulation);
  options.cancelled = cancelled;
  options.sample_period = sample_period;
  options.threads = 1;  // Monte Carlo and sweeps parallelise over samples, not inside one
  return options;
}

/// The metrics of `run()`; a parameter value the design check rejects (a DesignError, e.g. an
/// unstable theta-error matrix) gives nan metrics: a finding of the batch, not an error.
template <class Run>
SimulationMetrics metrics_of(Run run) {
  SimulationMetrics m;
  try {
    const SimulationSummary s = run();
    m.final_error = s.final_error;
    m.settling_time = s.settling_time;
    m.peak_u = s.peak_u;
    m.saturated_fraction = s.saturated_fraction;
    m.interrupted = s.interrupted;
  } catch (const DesignError&) {
    const double nan = std::numeric_limits<double>::quiet_NaN();
    m.final_error = m.settling_time = m.peak_u = m.saturated_fraction = nan;
  }
  return m;
}

}  // namespace

SimulationMetrics simulation_metrics(const Scenario& scenario, const std::function<bool()>& cancelled,
                                     std::optional<double> sample_period) {
  const SimulationOptions options = metrics_options(scenario, cancelled, sample_period);
  return metrics_of([&] { return simulate(scenario, options); });
}

SimulationMetrics simulation_metrics(const Scenario& scenario, const NetworkModel& model,
                                     const std::function<bool()>& cancelled, std::optional<double> sample_period) {
  const SimulationOptions options = metrics_options(scenario, cancelled, sample_period);
  return metrics_of([&] {
    return simulate(scenario, certify_network(scenario, model.graph, model.design, options.threads), options);
  });
}

}  // namespace formpursuit
