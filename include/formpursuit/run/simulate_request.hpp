#pragma once
/// @file
/// Simulate request: what a face asks of `simulate`, in the one shape both faces fill (the
/// command line, src/cli/simulate_command.cpp, and the Python keywords, src/python/module.cpp),
/// and the one builder that turns it into SimulationOptions. Both faces then give the same
/// options, the same defaults and the same refusals, in their own spelling of the names.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "formpursuit/model/scenario.hpp"
#include "formpursuit/run/simulation.hpp"

namespace formpursuit {

/// The options of `simulate` as a face receives them: an override left empty keeps the
/// scenario's `simulation` block; names are the spellings of core/enum_names.
struct SimulateRequest {
  std::optional<double> t_end, dt, rtol, atol;  ///< overrides of the scenario's block
  std::string method{"auto"};
  std::string linear_solver{"klu"};
  std::string klu_ordering{"colamd"};  ///< KLU's ordering (KluOrdering): colamd (today's bytes) or amd
  std::string controller{"robust"};
  std::optional<double> sample_period;  ///< s; the sampled-data law
  std::string coords{"physical"};
  bool verify{false};
  std::optional<std::vector<int>> drones_out;  ///< drone ids of the CSV (empty: none)
  std::string out;                             ///< the CSV path ("" none, "-" standard output)
  bool export_system{false};                   ///< the caller will export the continuous loop
  unsigned threads{0};
  bool force{false};
  /// Overrides of the sampled law's `links` and `noise` blocks (model/unreliable.hpp); the
  /// loss policy by its core/enum_names spelling.
  std::optional<double> loss;
  std::optional<std::string> loss_policy;
  std::optional<long> delay_samples;
  std::optional<std::uint64_t> link_seed;
  std::optional<double> noise_p, noise_v;
  std::optional<std::uint64_t> noise_seed;
  /// Actuator limits (model.md section 12, loop/saturation.hpp): u_max overrides the file's
  /// limits.u_max and every drone's u_max (m/s^2 per axis; +inf: no limit); anti_windup
  /// overrides limits.anti_windup, by its core/enum_names spelling.
  std::optional<double> u_max;
  std::optional<std::string> anti_windup;
  /// Inner-loop lag (model.md section 12, model/lag.hpp): overrides the file's inner_loop.tau
  /// and every drone's tau (s, >= 0; 0: no lag).
  std::optional<double> tau;
};

/// How a refusal names the options: the command line's `--linear-solver gmres`, or the Python
/// keywords' `linear_solver='gmres'`.
enum class OptionSpelling { command_line, python };

/// SimulationOptions::from_settings(scenario.simulation) with the request's overrides and
/// choices. The values' ranges are checked later, by prepare_simulation (the range table).
/// @throws UsageError, in this order, for: a name that is not one of the choices (method,
///         linear_solver, then coords and controller: "method: expected one of ..., got 'x'");
///         linear_solver gmres with method expm (CVODE's linear solver, and expm has none);
///         klu_ordering (not a choice; amd with linear_solver gmres or method expm, which
///         factor nothing with KLU);
///         export_system with a sample_period (the export is the continuous loop); loss,
///         noise_p, noise_v or delay_samples outside the range table's bounds; u_max outside
///         ranges::u_max (> 0, inf allowed); anti_windup not one of the schemes; tau outside
///         ranges::tau (finite, >= 0).
SimulationOptions simulation_options(const Scenario& scenario, const SimulateRequest& request,
                                     OptionSpelling spelling = OptionSpelling::command_line);

}  // namespace formpursuit
