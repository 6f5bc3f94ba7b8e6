#pragma once
/// @file
/// `--switch-seed S` (extensions.md section 4): the scenario with the seed of its random
/// switching signal replaced (the command line overrides the file).

#include <cstdint>

#include "formpursuit/model/scenario.hpp"

namespace formpursuit {

/// A copy of `scenario` whose `switching.random.seed` is `seed`.
/// @throws UsageError naming `option` unless the scenario has random switching.
Scenario with_switch_seed(const Scenario& scenario, std::uint64_t seed, const char* option = "--switch-seed");

}  // namespace formpursuit
