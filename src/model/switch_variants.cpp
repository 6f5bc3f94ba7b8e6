#include "formpursuit/model/switch_variants.hpp"

#include <cmath>
#include <functional>
#include <memory>
#include <string>

#include "formpursuit/core/errors.hpp"
#include "formpursuit/core/format.hpp"
#include "formpursuit/model/switching.hpp"

namespace formpursuit {
namespace {

void require_positive(double v, const char* option, const char* what) {
  if (!(std::isfinite(v) && v > 0.0))
    throw UsageError(std::string(option) + ": expected " + what + " > 0 s at every point, got " + format_significant(v, 10));
}

}  // namespace

Scenario with_switch_period(const Scenario& scenario, double period, const char* option) {
  if (!scenario.switching || !scenario.switching->periodic())
    throw UsageError(std::string(option) +
                     ": the scenario has no periodic switching schedule (\"switching\": {\"schedule\": [...], \"period\": P})");
  require_positive(period, option, "a period");
  auto sw = std::make_shared<Switching>(*scenario.switching);
  const double ratio = period / *sw->period;  // exactly 1 for the file's own period
  for (std::size_t k = 0; k < sw->schedule.size(); ++k) {
    sw->schedule[k].t *= ratio;
    if (k > 0 && !(sw->schedule[k].t > sw->schedule[k - 1].t))
      throw UsageError(std::string(option) + ": period " + format_significant(period, 10) +
                       " s rescales two switching times to the same instant; choose a longer period");
  }
  sw->period = period;
  if (!(period > sw->schedule.back().t))
    throw UsageError(std::string(option) + ": period " + format_significant(period, 10) +
                     " s rescales the last switching time to the period itself; choose another period");
  Scenario s = scenario;
  s.switching = std::move(sw);
  return s;
}

Scenario with_random_switching(const Scenario& scenario, const char* option,
                               const std::function<void(RandomDwell&)>& edit) {
  if (!scenario.switching || !scenario.switching->is_random())
    throw UsageError(std::string(option) + ": the scenario has no random switching (\"switching\": {\"random\": "
                     "{\"dwell\": ..., \"seed\": ...}})");
  auto sw = std::make_shared<Switching>(*scenario.switching);
  edit(*sw->random);
  Scenario s = scenario;
  s.switching = std::move(sw);
  return s;
}

Scenario with_switch_dwell(const Scenario& scenario, double dwell, const char* option) {
  return with_random_switching(scenario, option, [&](RandomDwell& random) {
    require_positive(dwell, option, "a dwell time");
    random.dwell = dwell;
  });
}

}  // namespace formpursuit
