#include "formpursuit/model/switch_seed.hpp"

#include <memory>
#include <string>

#include "formpursuit/core/errors.hpp"
#include "formpursuit/model/switching.hpp"

namespace formpursuit {

Scenario with_switch_seed(const Scenario& scenario, std::uint64_t seed, const char* option) {
  if (!scenario.switching || !scenario.switching->is_random())
    throw UsageError(std::string(option) + ": the scenario has no random switching (\"switching\": {\"random\": "
                     "{\"dwell\": ..., \"seed\": ...}})");
  auto sw = std::make_shared<Switching>(*scenario.switching);
  sw->random->seed = seed;
  Scenario s = scenario;
  s.switching = std::move(sw);
  return s;
}

}  // namespace formpursuit
