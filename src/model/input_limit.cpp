#include "formpursuit/model/input_limit.hpp"

#include "formpursuit/core/enum_names.hpp"
#include "formpursuit/core/errors.hpp"

namespace formpursuit {

Scenario with_u_max(const Scenario& scenario, double u_max) {
  Scenario s = scenario;
  s.limits.u_max = u_max;
  for (Drone& d : s.drones) d.u_max.reset();
  return s;
}

Scenario with_anti_windup(const Scenario& scenario, std::string_view name, bool simulate, const std::string& option) {
  const auto scheme = parse_enum<AntiWindup>(name);
  if (!scheme)
    throw UsageError(option + ": expected one of " + enum_choices<AntiWindup>(", ") + ", got '" + std::string(name) + "'");
  if (!simulate) throw UsageError(option +
                                  " acts on the simulated runs (the abscissae do not depend on it): add --simulate (Python: "
                                  "simulate=True)");
  Scenario s = scenario;
  s.limits.anti_windup = *scheme;
  return s;
}

void require_fixed_graph_for_limits(const Scenario& scenario, const std::string& option) {
  if (scenario.switching)
    throw UsageError(option + ": actuator limits are not supported with a switching topology yet (the saturated loop "
                     "runs on one fixed graph); remove the `switching` block");
}

}  // namespace formpursuit
