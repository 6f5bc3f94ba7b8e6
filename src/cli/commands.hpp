#pragma once
// Registration of the CLI's subcommands: each command file adds its subcommand to the
// app and returns the action to run when it is selected. The CLI only parses and calls
// the library; errors propagate as exceptions, mapped to exit codes in main.cpp.

#include <CLI/CLI.hpp>
#include <functional>
#include <string>

#include "formpursuit/batch/transport.hpp"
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

/// Runs `body` with the ranks of MPI_COMM_WORLD when an MPI launcher started more than one
/// (src/cli/mpi_transport.cpp; any exception on a rank then aborts the job after one `error:`
/// line, exit 2 for usage errors), else with nullptr: one process. Without MPI in the build,
/// always one process.
int run_with_ranks(const std::function<int(ChunkTransport*)>& body);

/// --samples and other counts: digits only, at least `minimum` (CLI11 would silently wrap
/// "-5" into a huge unsigned value).
CLI::Validator whole_number(unsigned minimum);

Action register_analyze(CLI::App& app);
Action register_simulate(CLI::App& app);
Action register_robust(CLI::App& app);
Action register_sweep(CLI::App& app);
Action register_montecarlo(CLI::App& app);
Action register_generate(CLI::App& app);

}  // namespace formpursuit::cli
