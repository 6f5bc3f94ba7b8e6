// `formpursuit generate`: a large, valid, deterministic scenario for scaling studies
// (include/formpursuit/generate.hpp, docs/performance.md).

#include <iostream>
#include <memory>
#include <string>

#include "commands.hpp"
#include "formpursuit/core/output_file.hpp"
#include "formpursuit/model/generate.hpp"
#include "formpursuit/io/report.hpp"

namespace formpursuit::cli {
namespace {

struct GenerateArguments {
  GenerateOptions options;
  std::string graph{"window"};
  std::string out;
};

int run_generate(const GenerateArguments& args) {
  GenerateOptions options = args.options;
  options.graph = *parse_enum<GeneratedGraph>(args.graph);  // --graph is checked against the same table
  const std::string text = generate_scenario_text(options);
  parse_scenario(text, "generated scenario");  // round-trip check: throws ScenarioError (exit 3) on a bug
  if (args.out.empty()) {
    write_standard_output(text);
  } else {
    write_file_atomically(args.out, text);
    std::cout << "scenario with " << args.options.drones << " drones written to " << args.out << '\n';
  }
  return 0;
}

}  // namespace

Action register_generate(CLI::App& app) {
  auto args = std::make_shared<GenerateArguments>();
  CLI::App* cmd = app.add_subcommand(
      "generate",
      "Write a large valid scenario (the scenario-file format) for scaling studies, the same bytes for\n"
      "the same seed: N drones circling points of a circle (the paper's Phi, one global design block),\n"
      "k_i* in [0.5, 4], |w_i| <= 0.2 k_i*, and a local acyclic graph: drone i > 1 hears i - 1 and 1-2\n"
      "random drones among i - 5 .. i - 2 (in-degree <= 3); S seers at evenly spaced ids, drone 1 first.");
  cmd->add_option("--drones", args->options.drones, "number of drones N, 1 .. 1000000")->required()->check(count_in(ranges::generate_drones));
  cmd->add_option("--seers", args->options.seers, "number of seers S (1 <= S <= N)")->required()->check(count_in(ranges::generate_seers));
  cmd->add_option("--seed", args->options.seed, "seed of the SplitMix64 generator, 0 .. 2^64 - 1")
      ->capture_default_str()
      ->check(count_in(ranges::seed));  // the validator montecarlo uses: "-1" is refused, not wrapped
  cmd->add_option("--graph", args->graph,
                  "window (default): i hears i - 1 and 1-2 of i - 5 .. i - 2, depth >= (N-1)/5;\n"
                  "lattice: drones on a cube lattice (10 m spacing, the formation offsets), each\n"
                  "hearing its lower x, y and z neighbours, depth <= 3 N^(1/3): settles far sooner")
      ->check(CLI::IsMember(enum_names<GeneratedGraph>()))
      ->type_name(enum_choices<GeneratedGraph>());
  cmd->add_flag("--undirected", args->options.undirected,
               "make every link two-way: the swarm becomes one strongly connected component with a\n"
               "symmetric Laplacian (in-degrees up to about twice the directed ones); analyze then\n"
               "computes L's spectrum densely, O(N^3): about 40 s at N = 4,000; simulate such swarms\n"
               "with --linear-solver gmres (the sparse LU fills)");
  cmd->add_option("--out", args->out, "write the scenario to FILE (atomically) instead of stdout")->type_name("FILE.json");
  return [args] { return run_generate(*args); };
}

}  // namespace formpursuit::cli
