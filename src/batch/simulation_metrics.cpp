#include "formpursuit/batch/simulation_metrics.hpp"

#include <cmath>
#include <limits>

#include "formpursuit/core/errors.hpp"
#include "formpursuit/run/simulation.hpp"

namespace formpursuit {
namespace {

SimulationOptions metrics_options(const Scenario& scenario, const std::function<bool()>& cancelled,
                                  std::optional<double> sample_period, bool force) {
  SimulationOptions options = SimulationOptions::from_settings(scenario.simulation);
  options.cancelled = cancelled;
  if (sample_period) options.sample_period = sample_period;  // else the file's simulation.sample_period
  options.force = force;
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
    m.run = s.metrics;
    m.interrupted = s.interrupted;
  } catch (const DesignError&) {
    const double nan = std::numeric_limits<double>::quiet_NaN();
    m.final_error = m.settling_time = m.peak_u = nan;
    m.rejected = true;
  }
  return m;
}

}  // namespace

std::vector<double> SimulationMetrics::values() const {
  std::vector<double> v{final_error, settling_time, peak_u};
  for (double x : run.values()) v.push_back(rejected ? std::numeric_limits<double>::quiet_NaN() : x);
  return v;
}

std::string SimulationMetrics::header() {
  std::string h = ",final_error,settling_time,peak_u";
  for (std::string_view name : kRunMetricNames) (h += ',') += name;
  return h;
}

std::size_t SimulationMetrics::columns() { return 3 + kRunMetricNames.size(); }

SimulationMetrics SimulationMetrics::from_values(const double* v) {
  SimulationMetrics m;
  m.final_error = v[0];
  m.settling_time = v[1];
  m.peak_u = v[2];
  m.rejected = std::isnan(v[3]);
  m.run.converged = v[3] == 1.0;
  m.run.rms_error = m.rejected ? 0.0 : v[4];
  m.run.saturated_fraction = m.rejected ? 0.0 : v[5];
  return m;
}

SimulationMetrics simulation_metrics(const Scenario& scenario, const std::function<bool()>& cancelled,
                                     std::optional<double> sample_period, bool force) {
  const SimulationOptions options = metrics_options(scenario, cancelled, sample_period, force);
  return metrics_of([&] { return simulate(scenario, options); });
}

SimulationMetrics simulation_metrics(const Scenario& scenario, const NetworkModel& model,
                                     const std::function<bool()>& cancelled, std::optional<double> sample_period,
                                     bool force) {
  const SimulationOptions options = metrics_options(scenario, cancelled, sample_period, force);
  return metrics_of([&] {
    return simulate(scenario, certify_network(scenario, model.graph, model.design, model.nominal, options.threads), options);
  });
}

void require_certified_base(const NetworkModel& model, bool simulate, bool force, const std::string& command) {
  if (!simulate && force) throw UsageError("--force applies only with --simulate");
  if (!simulate || force) return;
  require_certified(certify_network(model.scenario, model.graph, model.design, 1),
                    command + " --simulate refuses to simulate it; --force simulates it anyway");
}

}  // namespace formpursuit
