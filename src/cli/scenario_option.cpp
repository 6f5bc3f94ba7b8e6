// Options shared by several commands: the SCENARIO positional, --threads, whole numbers.

#include <algorithm>

#include "commands.hpp"

namespace formpursuit::cli {

void add_scenario_option(CLI::App& command, std::string& path) {
  command.add_option("SCENARIO", path,
                     "scenario file (JSON with comments, see docs/scenario-format.md); "
                     "default: the embedded paper scenario (data/scenarios/paper-sec4.json)")
      ->type_name("FILE");
}

Scenario load_scenario_or_default(const std::string& path) {
  return path.empty() ? paper_scenario() : load_scenario(path);
}

CLI::Validator thread_count() {
  return CLI::Validator(
      [](std::string& text) -> std::string {
        const bool digits = !text.empty() && text.size() <= 4 &&
                            std::all_of(text.begin(), text.end(), [](char c) { return c >= '0' && c <= '9'; });
        if (!digits || std::stoul(text) > 4096) return "expected a whole number 0 .. 4096, got '" + text + "'";
        return {};
      },
      "", "thread count");
}

CLI::Validator whole_number(unsigned minimum) {
  return CLI::Validator(
      [minimum](std::string& text) -> std::string {
        bool ok = !text.empty() && text.size() <= 20 &&
                  std::all_of(text.begin(), text.end(), [](char c) { return c >= '0' && c <= '9'; });
        try {
          ok = ok && std::stoull(text) >= minimum;
        } catch (const std::out_of_range&) {
          ok = false;  // beyond 2^64 - 1
        }
        if (!ok)
          return "expected a whole number >= " + std::to_string(minimum) + ", got '" + text + "'";
        return {};
      },
      "", "whole number");
}

}  // namespace formpursuit::cli
