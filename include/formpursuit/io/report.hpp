#pragma once
/// @file
/// Report (io): the `analyze` design report, as readable text and as the JSON of the
/// contract (docs/report.md explains every line and key).

#include <nlohmann/json.hpp>
#include <ostream>
#include <string>
#include <vector>

#include "formpursuit/certify/certification.hpp"
#include "formpursuit/core/format.hpp"
#include "formpursuit/core/output_file.hpp"
#include "formpursuit/model/scenario.hpp"
#include "formpursuit/run/analysis.hpp"

namespace formpursuit {

/// The JSON report with the keys of the contract (numbers round-trip exact).
nlohmann::json report_json(const Scenario& scenario, const NetworkCertificate& certificate);

/// The readable report: sections, aligned numbers, one PASS/FAIL line per check, warnings.
void write_report_text(std::ostream& out, const Scenario& scenario, const NetworkCertificate& certificate);

/// The whole `analyze` JSON: report_json of the certificate plus the keys
/// `feedforward_baseline` and (with a sample period) `sampled` (docs/report.md).
nlohmann::json report_json(const Scenario& scenario, const Analysis& analysis);

/// The whole `analyze` text: the certificate's report, then the feedforward baseline's and
/// the sampled-data law's sections.
void write_report_text(std::ostream& out, const Scenario& scenario, const Analysis& analysis);

}  // namespace formpursuit
