#pragma once
/// @file
/// Inner-loop lag (model.md section 12, extensions.md section 3): the applied acceleration a_i
/// of drone i obeys, per axis,
///     tau_i a_i' = sat(u_i) - a_i,   v_i' = -k_i v_i + a_i,
/// 3 more states per drone with tau_i > 0; tau_i = 0 (the default) is the drone of section 1
/// (v_i' = -k_i v_i + sat(u_i)), with no extra state. tau_i is the drone's own `tau` if it has
/// one, else the scenario's `inner_loop.tau`; `--tau S` (simulate) and a sweep's tau point set
/// every drone's tau at once.

#include <optional>
#include <vector>

#include "formpursuit/model/scenario.hpp"

namespace formpursuit {

/// tau_i of drone `index` (s): its own `tau`, else `inner_loop.tau`.
double drone_lag(const Scenario& scenario, std::size_t index);

/// Every drone's tau_i, indexed like Scenario::drones.
std::vector<double> drone_lags(const Scenario& scenario);

/// True if some drone has tau_i > 0.
bool any_lag(const Scenario& scenario);

/// The scenario with every drone's tau set to `tau` (inner_loop.tau = tau, every drone's own
/// `tau` removed); the scenario unchanged for nullopt.
Scenario with_lag(const Scenario& scenario, std::optional<double> tau);

}  // namespace formpursuit
