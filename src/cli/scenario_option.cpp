// Options shared by several commands: the SCENARIO positional, --threads, whole numbers, and
// the validators that read numbers by the one range table (model/ranges.hpp).

#include <algorithm>
#include <cstdint>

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

void add_progress_flags(CLI::App& command, ProgressFlags& flags) {
  CLI::Option* on = command.add_flag(
      "--progress", flags.on,
      "report progress on stderr even when it is not a terminal: a line 'progress: ...' at the\n"
      "start, at most every 5 s and at the end (default: on a terminal one line rewritten in place;\n"
      "otherwise a line every 5 s once the run has taken 5 s, nothing for a shorter run)");
  CLI::Option* off = command.add_flag("--no-progress", flags.off, "no progress display on stderr");
  on->excludes(off);
}

CLI::Validator thread_count() { return count_in(ranges::threads); }

CLI::Validator count_in(const CountRange& range) {
  return CLI::Validator(
      [range](std::string& text) -> std::string { return count_text_violation(range, text).value_or(""); }, "",
      "whole number");
}

CLI::Validator real_in(const RealRange& range) {
  return CLI::Validator(
      [range](std::string& text) -> std::string { return option_text_violation(range, text).value_or(""); }, "",
      "number");
}

}  // namespace formpursuit::cli
