#include "formpursuit/batch/simulation_metrics.hpp"

#include <limits>

#include "formpursuit/core/errors.hpp"
#include "formpursuit/run/simulation.hpp"

namespace formpursuit {
SimulationMetrics simulation_metrics(const Scenario& scenario, const std::function<bool()>& cancelled,
                                     std::optional<double> sample_period) {
  SimulationOptions options = SimulationOptions::from_settings(scenario.simulation);
  options.cancelled = cancelled;
  options.sample_period = sample_period;
  options.threads = 1;  // Monte Carlo and sweeps parallelise over samples, not inside one
  SimulationMetrics m;
  try {
    const SimulationSummary s = simulate(scenario, options);
    m.final_error = s.final_error;
    m.settling_time = s.settling_time;
    m.peak_u = s.peak_u;
    m.interrupted = s.interrupted;
  } catch (const DesignError&) {
    const double nan = std::numeric_limits<double>::quiet_NaN();
    m.final_error = m.settling_time = m.peak_u = nan;
  }
  return m;
}

}  // namespace formpursuit
