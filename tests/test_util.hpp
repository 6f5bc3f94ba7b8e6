#pragma once
// Helpers shared by the tests: data paths, reading a whole file, temporary files and running
// the CLI binary.

#include <algorithm>
#include <complex>
#include <cstdio>
#include <limits>
#include <string>
#include <vector>

#include "formpursuit/batch/sweep.hpp"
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

/// Expects (GoogleTest, non-fatal) that the run `r` exited with `code` and wrote one line to
/// stderr, starting with "error: " and containing `phrase`: the CLI's one-line error contract.
void expect_one_error_line(const CommandResult& r, int code, const std::string& phrase);

/// tests/data/uncertified/order-12-target.json: a scenario whose nominal design is not
/// certified (analyze exits 4, simulate and the batch commands refuse it without --force).
/// min_k |spectrum[k] - l|: how far an eigenvalue is from a computed spectrum (+inf if empty).
inline double distance_to_spectrum(std::complex<double> l, const std::vector<std::complex<double>>& spectrum) {
  double best = std::numeric_limits<double>::infinity();
  for (const auto& m : spectrum) best = std::min(best, std::abs(m - l));
  return best;
}

/// A sweep over `param` at the given values (SweepSpec::values), with or without --simulate.
inline SweepSpec sweep_at(const std::string& param, std::vector<double> values, bool simulate) {
  SweepSpec spec;
  spec.param = param;
  spec.values = std::move(values);
  spec.simulate = simulate;
  return spec;
}

inline std::string uncertified_scenario_path() { return source_path("tests/data/uncertified/order-12-target.json"); }

}  // namespace formpursuit::test
