// `formpursuit analyze`: synthesise and certify the controller, print the report and/or
// write its JSON.

#include <iostream>
#include <memory>
#include <string>

#include "commands.hpp"
#include "formpursuit/core/output_file.hpp"
#include "formpursuit/io/report.hpp"
#include "formpursuit/run/analysis.hpp"

namespace formpursuit::cli {
namespace {

struct AnalyzeOptions {
  std::string scenario;
  std::string json;
  double sample_period{0.0};
  CLI::Option* sample_opt{nullptr};
  unsigned threads{0};  ///< per-drone certification workers; 0: the number of cores
};

int run_analyze(const AnalyzeOptions& options) {
  const Scenario scenario = load_scenario_or_default(options.scenario);
  AnalysisOptions request;
  request.threads = options.threads;
  request.sample_period = scenario.simulation.sample_period;  // the file's, which the option overrides
  if (options.sample_opt->count() > 0) request.sample_period = options.sample_period;
  const Analysis analysis = analyze(scenario, request);
  // The report is written in full first; a failing nominal check is then exit 4
  // (extensions.md section 2), a w_i outside W_i stays a finding (exit 0).
  if (options.json == "-") {
    write_standard_output(report_json(scenario, analysis).dump(2) + "\n");
    require_certified(analysis.certificate);
    return 0;
  }
  write_report_text(std::cout, scenario, analysis);
  if (!options.json.empty()) {
    write_file_atomically(options.json, report_json(scenario, analysis).dump(2) + "\n");
    std::cout << "JSON report written to " << options.json << '\n';
  }
  check_standard_output();  // the report is out (or the write error reported) before the verdict
  require_certified(analysis.certificate);
  return 0;
}
}  // namespace

Action register_analyze(CLI::App& app) {
  auto options = std::make_shared<AnalyzeOptions>();
  CLI::App* cmd = app.add_subcommand(
      "analyze",
      "Synthesise the controller and certify it: Riccati solution Theta and gain F, graph assumptions,\n"
      "L1's spectrum and the exact mu_theta threshold, each drone's internal model, gains K_i and L_i,\n"
      "closed-loop eigenvalues at w = 0 and at the scenario's w_i, regulator-equation residuals and the\n"
      "predicted consensus bias. A w_i outside its robustness set is a FAIL line, not an error (exit 0);\n"
      "any other FAIL (ARE residual, Theta, pole placement, Abar_ci(0), regulator or output residual,\n"
      "theta-error matrix) means the design is not certified: the report is still written, then exit 4.\n"
      "See docs/report.md for every line of the report.");
  add_scenario_option(*cmd, options->scenario);
  cmd->add_option("--json", options->json, "also write the report as JSON to FILE; '-' prints only the JSON on stdout")
      ->type_name("FILE|-");
  options->sample_opt =
      cmd->add_option("--sample-period", options->sample_period,
                      "also certify the sampled-data law with period T (model.md section 9): spectral radius of\n"
                      "the exact discrete-time loop and the largest stable T (bisection); T >= 1e-9 s")
          ->type_name("T")
          ->check(real_in(ranges::sample_period));
  cmd->add_option("--threads", options->threads,
                  "worker threads of the per-drone certification (default or 0: the number of cores); the\n"
                  "report is byte-identical for any K")
      ->type_name("K")
      ->check(thread_count());
  return [options] { return run_analyze(*options); };
}

}  // namespace formpursuit::cli
