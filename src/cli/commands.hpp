#pragma once
// Registration of the CLI's subcommands: each command file adds its subcommand to the
// app and returns the action to run when it is selected. The CLI only parses and calls
// the library; errors propagate as exceptions, mapped to exit codes in main.cpp.

#include <CLI/CLI.hpp>
#include <functional>
#include <string>

#include "formpursuit/batch/launcher.hpp"
#include "formpursuit/batch/transport.hpp"
#include "formpursuit/core/progress.hpp"
#include "formpursuit/model/ranges.hpp"
#include "formpursuit/model/scenario.hpp"

namespace formpursuit::cli {

using Action = std::function<int()>;

/// Adds the optional positional SCENARIO (default: the embedded paper scenario).
void add_scenario_option(CLI::App& command, std::string& path);

/// Loads `path`, or the embedded paper scenario when it is empty.
Scenario load_scenario_or_default(const std::string& path);

/// --threads K: digits only, 0 .. 4096 (0: the number of cores). CLI11 alone would wrap
/// "-1" into a huge unsigned, and thousands of threads fail to start.
CLI::Validator thread_count();

/// The library's run_with_ranks (formpursuit/batch/launcher.hpp): the ranks of an MPI launcher,
/// with the MPI module loaded only then.
using formpursuit::run_with_ranks;

/// A count of the range table: digits only, range.lo .. range.hi, count_text_violation's words
/// ("--samples: expected a whole number 1 .. 100000000, got '1e9'").
CLI::Validator count_in(const CountRange& range);

/// A real number of the range table, read strictly (decimal only: no hexadecimal, no trailing
/// junk, inf only where the table allows it) and checked against the same bounds and words as
/// the scenario file ("--rtol: expected a number >= 1e-15, got 1e-300; ...", exit 2).
CLI::Validator real_in(const RealRange& range);

/// --progress / --no-progress (core/progress.hpp says what each prints).
struct ProgressFlags {
  bool on{false};
  bool off{false};
  ProgressMode mode() const { return off ? ProgressMode::never : on ? ProgressMode::always : ProgressMode::automatic; }
};

/// Adds --progress and --no-progress (mutually exclusive) to `command`.
void add_progress_flags(CLI::App& command, ProgressFlags& flags);

Action register_analyze(CLI::App& app);
Action register_simulate(CLI::App& app);
Action register_robust(CLI::App& app);
Action register_sweep(CLI::App& app);
Action register_montecarlo(CLI::App& app);
Action register_generate(CLI::App& app);

}  // namespace formpursuit::cli
