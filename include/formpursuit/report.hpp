#pragma once
/// @file
/// Report (io): the `analyze` design report, as readable text and as the JSON of the
/// contract (docs/report.md explains every line and key).

#include <nlohmann/json.hpp>
#include <ostream>
#include <string>
#include <vector>

#include "formpursuit/certification.hpp"
#include "formpursuit/scenario.hpp"

namespace formpursuit {

/// Round-trip exact text of a double (`%.17g`); non-finite values as inf, -inf, nan.
std::string format_exact(double value);

/// The JSON report with the keys of the contract (numbers round-trip exact).
/// Items joined by ", "; a list of more than 24 shows its first 10 and last 4 items and the
/// count, so that text reports stay readable for swarms of thousands (the JSON keeps all).
std::string elided_list(const std::vector<std::string>& items);

nlohmann::json report_json(const Scenario& scenario, const NetworkCertificate& certificate);

/// The readable report: sections, aligned numbers, one PASS/FAIL line per check, warnings.
void write_report_text(std::ostream& out, const Scenario& scenario, const NetworkCertificate& certificate);

/// Writes `text` to `path` through a temporary file in the same directory and a rename,
/// so that a failed run never leaves a half-written file.
/// @throws std::runtime_error if the file cannot be written.
void write_file_atomically(const std::string& path, const std::string& text);

}  // namespace formpursuit
