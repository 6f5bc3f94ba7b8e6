#pragma once
/// @file
/// Exception types, one per exit class of the user-facing contract
/// (docs/interface.md): the CLI maps each to its exit code.

#include <stdexcept>
#include <string>

namespace formpursuit {

/// Command-line usage error (exit 2).
class UsageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Invalid scenario file (exit 3). `path()` is the JSON path of the offending
/// value (e.g. `drones[2] (id 3).formation.Phi`), empty for file-level errors.
class ScenarioError : public std::runtime_error {
 public:
  ScenarioError(const std::string& path, const std::string& message)
      : std::runtime_error(path.empty() ? message : path + ": " + message), path_(path) {}
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

/// The nominal design is infeasible (exit 4): an assumption fails, poles
/// cannot be placed, or a nominal closed-loop matrix is not Hurwitz.
class DesignError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// A numerical routine failed (exit 5), e.g. the integrator gave up.
class NumericalError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace formpursuit
