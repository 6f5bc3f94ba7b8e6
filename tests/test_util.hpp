#pragma once
// Helpers shared by the tests: data paths and running the CLI binary.

#include <cstdio>
#include <string>

#include "formpursuit/errors.hpp"
#include "formpursuit/scenario.hpp"

namespace formpursuit::test {

inline std::string source_path(const std::string& relative) { return std::string(FORMPURSUIT_SOURCE_DIR) + "/" + relative; }

inline Scenario load_data_scenario(const std::string& name) { return load_scenario(source_path("data/scenarios/" + name)); }

struct CommandResult {
  int exit_code{-1};
  std::string out;  ///< stdout
  std::string err;  ///< stderr
};

/// Runs `formpursuit ARGS` through the shell, capturing stdout and stderr.
CommandResult run_cli(const std::string& args);

}  // namespace formpursuit::test
