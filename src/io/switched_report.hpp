#pragma once
// The `analyze` report's switching section (model.md section 10, docs/report.md): text and
// JSON of a SwitchedCertificate. Private to io (report.cpp calls it).

#include <nlohmann/json.hpp>
#include <ostream>

#include "formpursuit/certify/switched.hpp"
#include "formpursuit/model/scenario.hpp"

namespace formpursuit {

/// Adds the keys `switching` (signal, per-graph and union assumptions, the reference graph)
/// and, for a periodic schedule, `rho_eta`, `rho_theta`, `rate_eta`, `rate_theta`,
/// `switched_consensus_bias` and `switched_converges` to the report `j`.
void add_switched_json(nlohmann::json& j, const Scenario& scenario, const SwitchedCertificate& c);

/// The text section "Switching topologies".
void write_switched_text(std::ostream& out, const Scenario& scenario, const SwitchedCertificate& c);

}  // namespace formpursuit
