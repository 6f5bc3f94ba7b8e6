// formpursuit: command-line entry point. Parses the subcommand, runs it, and maps every
// exception to the exit codes of the contract (docs/interface.md).

#include <csignal>
#include <cstdio>
#include <iostream>
#include <string>
#include <utility>
#include <vector>

#include "commands.hpp"
#include "formpursuit/core/errors.hpp"
#include "formpursuit/core/format.hpp"
#include "formpursuit/core/interrupt.hpp"
#include "formpursuit/core/output_file.hpp"

namespace {

/// The one `error:` line of every failure. Its text quotes user input (file names, JSON keys,
/// command-line words), so control characters are escaped: a crafted input cannot end the line
/// and forge one of its own, nor send terminal escapes.
int fail(int code, const std::string& message) {
  std::cerr << "error: " << formpursuit::escape_control(message) << '\n';
  return code;
}

/// Runs the selected command; every command's standard output is checked here, in one place,
/// so that `> /dev/full` is an error (exit 1) whichever command wrote.
int run_selected(const CLI::App& app, const std::vector<std::pair<std::string, formpursuit::cli::Action>>& commands) {
  for (const auto& [name, action] : commands) {
    if (!app.got_subcommand(name)) continue;
    const int code = action();
    formpursuit::check_standard_output();
    return code;
  }
  return fail(2, "no command given (run with --help for usage)");
}

bool has_subcommand(const CLI::App& app, const std::string& name) {
  try {
    app.get_subcommand(name);
    return true;
  } catch (const CLI::OptionNotFound&) {
    return false;
  }
}

}  // namespace

int main(int argc, char** argv) {
  formpursuit::buffer_standard_output();  // before any output: see check_standard_output
  formpursuit::exit_on_interrupt();       // Ctrl-C outside a run that polls it: `error: interrupted`, 130
  CLI::App app{
      "formpursuit: design, certify and simulate a robust cooperative formation-pursuit protocol for drone\n"
      "swarms without GPS (Gao, Zhang, Li, Cai, Drones 2024, 8, 455).\n\n"
      "Every command takes an optional SCENARIO file (JSON, comments allowed); without one it uses the\n"
      "embedded paper scenario (data/scenarios/paper-sec4.json). Exit codes: 0 success, 2 usage,\n"
      "3 invalid scenario, 4 infeasible design, 5 numerical failure, 130 interrupted, 1 other.",
      "formpursuit"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "formpursuit 0.1.0");
  formpursuit::cli::Action selected;
  const formpursuit::cli::Action analyze = formpursuit::cli::register_analyze(app);
  const formpursuit::cli::Action simulate = formpursuit::cli::register_simulate(app);
  const formpursuit::cli::Action robust = formpursuit::cli::register_robust(app);
  const formpursuit::cli::Action sweep = formpursuit::cli::register_sweep(app);
  const formpursuit::cli::Action montecarlo = formpursuit::cli::register_montecarlo(app);
  const formpursuit::cli::Action generate = formpursuit::cli::register_generate(app);
  if (argc > 1 && argv[1][0] != '-' && !has_subcommand(app, argv[1])) {
    std::string names;
    for (const CLI::App* sub : app.get_subcommands([](const CLI::App*) { return true; })) {
      if (!names.empty()) names += ", ";
      names += sub->get_name();
    }
    return fail(2, "unknown command '" + std::string(argv[1]) + "'; the commands are " + names +
                       " (run with --help for usage)");
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    // CLI11's own exit codes are mapped to the contract's usage code 2.
    return fail(2, std::string(e.what()) + " (run with --help for usage)");
  }
  try {
    return run_selected(app, {{"analyze", analyze},
                              {"simulate", simulate},
                              {"robust", robust},
                              {"sweep", sweep},
                              {"montecarlo", montecarlo},
                              {"generate", generate}});
  } catch (const formpursuit::UsageError& e) {
    return fail(2, e.what());
  } catch (const formpursuit::ScenarioError& e) {
    return fail(3, e.what());
  } catch (const formpursuit::DesignError& e) {
    return fail(4, std::string("design infeasible: ") + e.what());
  } catch (const formpursuit::NumericalError& e) {
    return fail(5, std::string("numerical failure: ") + e.what());
  } catch (const std::exception& e) {
    return fail(1, e.what());
  }
}
