#include "formpursuit/model/input_limit.hpp"

#include "formpursuit/core/errors.hpp"

namespace formpursuit {

Scenario with_u_max(const Scenario& scenario, double u_max) {
  Scenario s = scenario;
  s.limits.u_max = u_max;
  for (Drone& d : s.drones) d.u_max.reset();
  return s;
}

void require_fixed_graph_for_limits(const Scenario& scenario, const std::string& option) {
  if (scenario.switching)
    throw UsageError(option + ": actuator limits are not supported with a switching topology yet (the saturated loop "
                     "runs on one fixed graph); remove the `switching` block");
}

}  // namespace formpursuit
