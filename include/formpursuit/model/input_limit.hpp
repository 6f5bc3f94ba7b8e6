#pragma once
/// @file
/// Actuator limits as a scenario variant (model.md section 12, extensions.md section 4): the
/// scenario with every drone's limit set to one value, what `sweep --param u_max` and
/// `montecarlo --u-max-dist` run. The run reads a drone's limit as its own `u_max`, else
/// `limits.u_max` (loop/saturation.hpp drone_input_limits); `simulate --u-max A` overrides both
/// through SimulationOptions::u_max, and this variant gives every drone the same A, so a run of
/// the variant equals `simulate --u-max A` bit for bit.

#include <string>
#include <string_view>

#include "formpursuit/model/scenario.hpp"

namespace formpursuit {

/// A copy of `scenario` with limits.u_max = `u_max` (m/s^2 per axis; +inf: no limit) and every
/// drone's own `u_max` removed; limits.anti_windup and everything else unchanged.
Scenario with_u_max(const Scenario& scenario, double u_max);

/// The batch commands' `--anti-windup NAME` (Python `anti_windup=`; docs/flight-loop.md
/// section 3): a copy of `scenario` with limits.anti_windup = the scheme named, what every
/// `--simulate` run of a sweep or Monte Carlo then uses (as simulate --anti-windup overrides the
/// file's). The abscissae do not depend on it.
/// @throws UsageError naming `option`: a name not among the schemes (core/enum_names), or
///         `simulate` false (only the runs use it).
Scenario with_anti_windup(const Scenario& scenario, std::string_view name, bool simulate, const std::string& option);

/// A batch that sets actuator limits (`option`: "--param u_max", "--u-max-dist") refuses a
/// switching scenario before its first run: the saturated loop runs on one fixed graph (the
/// run itself refuses the combination, run/simulation.cpp), and the sweep's static model would
/// otherwise run the top-level `edges`.
/// @throws UsageError naming `option` when the scenario has a `switching` block.
void require_fixed_graph_for_limits(const Scenario& scenario, const std::string& option);

}  // namespace formpursuit
