#pragma once
// Helpers shared by the tests: data paths, reading a whole file, temporary files and running
// the CLI binary.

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

/// The whole content of the file at `path`, byte for byte; "" when it cannot be opened.
std::string slurp(const std::string& path);

/// A per-process file name /tmp/formpursuit-test-PID-NAME, removed (with the digest file a
/// batch run writes beside it, batch/resume_file) on construction and when the test ends.
class TempFile {
 public:
  explicit TempFile(const std::string& name);
  ~TempFile();
  TempFile(const TempFile&) = delete;
  TempFile& operator=(const TempFile&) = delete;
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

struct CommandResult {
  int exit_code{-1};
  std::string out;  ///< stdout
  std::string err;  ///< stderr
};

/// Runs `formpursuit ARGS` through the shell, capturing stdout and stderr.
CommandResult run_cli(const std::string& args);

}  // namespace formpursuit::test
