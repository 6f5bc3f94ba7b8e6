// `formpursuit analyze`: synthesise and certify the controller, print the report and/or
// write its JSON.

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <iostream>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "commands.hpp"
#include "formpursuit/certify/certification.hpp"
#include "formpursuit/loop/feedforward.hpp"
#include "formpursuit/core/errors.hpp"
#include "formpursuit/loop/sampled_data.hpp"
#include "formpursuit/io/report.hpp"

namespace formpursuit::cli {
namespace {

struct AnalyzeOptions {
  std::string scenario;
  std::string json;
  double sample_period{0.0};
  CLI::Option* sample_opt{nullptr};
  unsigned threads{0};  ///< per-drone certification workers; 0: the number of cores
};

/// --sample-period: the sampled loop's spectral radius at T and the largest stable T.
nlohmann::json sampled_json(const SampledStability& st, double T_max) {
  return {{"sample_period", st.T},          {"spectral_radius", st.spectral_radius},
          {"stable", st.stable()},          {"consensus_radius", st.consensus_radius},
          {"theta_radius", st.theta_radius}, {"drone_radius", st.drone_radius},
          {"largest_stable_period", T_max}};
}

void write_sampled_text(std::ostream& out, const SampledStability& st, double T_max) {
  out << "\nSampled-data law (model.md section 9), T = " << std::setprecision(6) << st.T << " s\n";
  out << "  spectral radius (exosystem and consensus-zero modes excluded): " << std::setprecision(10)
      << st.spectral_radius << (st.stable() ? " stable" : " unstable") << "\n";
  std::vector<std::string> drones;
  for (double r : st.drone_radius) {
    std::ostringstream one;
    one << std::setprecision(10) << r;
    drones.push_back(one.str());
  }
  out << "  consensus " << st.consensus_radius << ", theta error " << st.theta_radius << ", drones "
      << elided_list(drones);
  out << "\n  largest stable sample period: " << std::setprecision(6) << T_max << " s\n";
}

nlohmann::json matrix_json(const Eigen::MatrixXd& M) {
  nlohmann::json rows = nlohmann::json::array();
  for (Eigen::Index i = 0; i < M.rows(); ++i) {
    nlohmann::json row = nlohmann::json::array();
    for (Eigen::Index j = 0; j < M.cols(); ++j) row.push_back(M(i, j));
    rows.push_back(row);
  }
  return rows;
}

/// The feedforward baseline's predicted steady error (model.md section 8), per drone.
nlohmann::json baseline_json(const std::vector<FeedforwardSteadyError>& errors, double abscissa) {
  nlohmann::json drones = nlohmann::json::array();
  for (const auto& e : errors)
    drones.push_back({{"id", e.id}, {"steady_error_amplitude", e.amplitude}, {"E", matrix_json(e.E)},
                      {"regulator_residual", e.residual}});
  return {{"abscissa", abscissa}, {"drones", drones}};
}

void write_baseline_text(std::ostream& out, const std::vector<FeedforwardSteadyError>& errors, double abscissa,
                         double t_end) {
  out << "\nFeedforward baseline (model.md section 8, --controller feedforward)\n";
  out << "  abscissa (non-exosystem modes): " << std::setprecision(6) << abscissa << (abscissa < 0 ? " stable" : " unstable")
      << "\n";
  for (const auto& e : errors)
    out << "  drone " << e.id << ": predicted steady error (C X - Pi_i) varpi_i(t), amplitude over [0, " << t_end
        << "] s: " << std::setprecision(6) << e.amplitude << " m (regulator residual " << std::setprecision(3)
        << e.residual << ")\n";
}

int run_analyze(const AnalyzeOptions& options) {
  const Scenario scenario = load_scenario_or_default(options.scenario);
  const NetworkCertificate certificate = certify_network(scenario, options.threads);
  const auto baseline = feedforward_steady_errors(scenario, certificate.design);
  const double baseline_abscissa = feedforward_abscissa(scenario, certificate);
  std::optional<SampledStability> sampled;
  double T_max = 0.0;
  if (options.sample_opt->count() > 0) {
    if (!(std::isfinite(options.sample_period) && options.sample_period > 0.0))
      throw UsageError("--sample-period must be a positive number");
    sampled = sampled_stability(scenario, certificate, options.sample_period);
    T_max = largest_stable_period(scenario, certificate);
  }
  auto json = [&] {
    nlohmann::json j = report_json(scenario, certificate);
    j["feedforward_baseline"] = baseline_json(baseline, baseline_abscissa);
    if (sampled) j["sampled"] = sampled_json(*sampled, T_max);
    return j;
  };
  if (options.json == "-") {
    std::cout << json().dump(2) << '\n';
    return 0;
  }
  write_report_text(std::cout, scenario, certificate);
  write_baseline_text(std::cout, baseline, baseline_abscissa, scenario.simulation.t_end);
  if (sampled) write_sampled_text(std::cout, *sampled, T_max);
  if (!options.json.empty()) {
    write_file_atomically(options.json, json().dump(2) + "\n");
    std::cout << "JSON report written to " << options.json << '\n';
  }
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
      "predicted consensus bias. A w_i outside its robustness set is a FAIL line, not an error (exit 0).\n"
      "See docs/report.md for every line of the report.");
  add_scenario_option(*cmd, options->scenario);
  cmd->add_option("--json", options->json, "also write the report as JSON to FILE; '-' prints only the JSON on stdout")
      ->type_name("FILE|-");
  options->sample_opt =
      cmd->add_option("--sample-period", options->sample_period,
                      "also certify the sampled-data law with period T (model.md section 9): spectral radius of\n"
                      "the exact discrete-time loop and the largest stable T (bisection)")
          ->type_name("T");
  cmd->add_option("--threads", options->threads,
                  "worker threads of the per-drone certification (default or 0: the number of cores); the\n"
                  "report is byte-identical for any K")
      ->type_name("K")
      ->check(thread_count());
  return [options] { return run_analyze(*options); };
}

}  // namespace formpursuit::cli
