#pragma once
// The `analyze` report's inner-loop lag section (model.md section 12, docs/report.md): text and
// JSON of the per-drone lag facts (certify/lag.hpp). Private to io (report.cpp calls it).

#include <nlohmann/json.hpp>
#include <ostream>
#include <vector>

#include "formpursuit/certify/lag.hpp"
#include "formpursuit/model/scenario.hpp"

namespace formpursuit {

/// Adds the key `lag`: {"drones": [{"id", "tau", "tau_max" (a number, or "unbounded"),
/// "w", "w_in_W_tau", "W_tau": [{"w_lo", "w_hi", "margin", "w_at_margin"}, ...]}]}: W_tau is
/// W_i(tau_i) with the interval keys of `robust --out`.
void add_lag_json(nlohmann::json& j, const Scenario& scenario, const std::vector<DroneLag>& lag);

/// The text section "Inner-loop lag".
void write_lag_text(std::ostream& out, const Scenario& scenario, const std::vector<DroneLag>& lag);

}  // namespace formpursuit
