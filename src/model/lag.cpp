#include "formpursuit/model/lag.hpp"

#include <algorithm>

namespace formpursuit {

double drone_lag(const Scenario& scenario, std::size_t index) {
  return scenario.drones.at(index).tau.value_or(scenario.inner_loop.tau);
}

std::vector<double> drone_lags(const Scenario& scenario) {
  std::vector<double> out;
  out.reserve(scenario.drones.size());
  for (std::size_t i = 0; i < scenario.drones.size(); ++i) out.push_back(drone_lag(scenario, i));
  return out;
}

bool any_lag(const Scenario& scenario) {
  const std::vector<double> lags = drone_lags(scenario);
  return std::any_of(lags.begin(), lags.end(), [](double tau) { return tau > 0.0; });
}

Scenario with_lag(const Scenario& scenario, std::optional<double> tau) {
  if (!tau) return scenario;
  Scenario s = scenario;
  s.inner_loop.tau = *tau;
  for (Drone& d : s.drones) d.tau.reset();
  return s;
}

}  // namespace formpursuit
