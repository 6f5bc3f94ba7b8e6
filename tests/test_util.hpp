#pragma once
// Helpers shared by the tests: data paths and running the CLI binary.

#include <cstdio>
#include <string>

#include "formpursuit/core/errors.hpp"
#include "formpursuit/model/generate.hpp"
#include "formpursuit/model/scenario.hpp"

namespace formpursuit::test {

inline std::string source_path(const std::string& relative) { return std::string(FORMPURSUIT_SOURCE_DIR) + "/" + relative; }

inline Scenario load_data_scenario(const std::string& name) { return load_scenario(source_path("data/scenarios/" + name)); }

/// `formpursuit generate --drones N --seers S --seed SEED` as a Scenario.
inline Scenario generated_scenario(int drones, int seers, std::uint64_t seed) {
  GenerateOptions o;
  o.drones = drones;
  o.seers = seers;
  o.seed = seed;
  return generate_scenario(o);
}

struct CommandResult {
  int exit_code{-1};
  std::string out;  ///< stdout
  std::string err;  ///< stderr
};

/// Runs `formpursuit ARGS` through the shell, capturing stdout and stderr.
CommandResult run_cli(const std::string& args);

}  // namespace formpursuit::test
