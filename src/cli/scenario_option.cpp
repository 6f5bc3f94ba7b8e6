// The SCENARIO positional shared by every command.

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

}  // namespace formpursuit::cli
