#pragma once
/// @file
/// The switching signal's time scale changed (model.md section 10; `sweep --param period|dwell`,
/// extensions.md section 4): a periodic schedule rescaled to a new period, or a random
/// signal given a new dwell time. The graphs, their order and the seed are unchanged.

#include <functional>

#include "formpursuit/model/scenario.hpp"
#include "formpursuit/model/switching_types.hpp"

namespace formpursuit {

/// A copy of `scenario` whose periodic schedule has period `period`, every switching time
/// scaled in proportion: t_k' = t_k r with r = period / P (P the file's period), so every
/// interval D_k' = r D_k and the period's graph sequence and the reference (time-averaged)
/// graph are the same. r = 1 (period = P) gives the file's times bit for bit.
/// @throws UsageError naming `option` unless the scenario has a periodic switching schedule,
///         or unless period is finite and > 0 (and the scaled times stay strictly increasing
///         and below the period, which only rounding at extreme ratios can break).
Scenario with_switch_period(const Scenario& scenario, double period, const char* option = "--param period");

/// A copy of `scenario` whose random switching signal (`switching.random`) is changed by
/// `edit`; the one check and copy behind with_switch_dwell and with_switch_seed.
/// @throws UsageError naming `option` unless the scenario has random switching (and whatever
///         `edit` throws, with the scenario unchanged).
Scenario with_random_switching(const Scenario& scenario, const char* option,
                               const std::function<void(RandomDwell&)>& edit);

/// A copy of `scenario` whose random switching signal has dwell time `dwell` (the seed and
/// graphs unchanged: the graph sequence g_k is the same, only the instants k tau move).
/// @throws UsageError naming `option` unless the scenario has random switching, or unless
///         dwell is finite and > 0.
Scenario with_switch_dwell(const Scenario& scenario, double dwell, const char* option = "--param dwell");

}  // namespace formpursuit
