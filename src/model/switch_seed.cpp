#include "formpursuit/model/switch_seed.hpp"

#include "formpursuit/model/switch_variants.hpp"
#include "formpursuit/model/switching.hpp"

namespace formpursuit {

Scenario with_switch_seed(const Scenario& scenario, std::uint64_t seed, const char* option) {
  return with_random_switching(scenario, option, [&](RandomDwell& random) { random.seed = seed; });
}

}  // namespace formpursuit
