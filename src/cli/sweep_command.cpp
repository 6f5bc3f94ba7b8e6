// `formpursuit sweep`: the per-drone and network abscissa along one parameter (w_<id>, w,
// mu_eta, mu_theta), or the sampled loop's spectral radii along the sample period T,
// optionally with a simulation per point.

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>
#include <optional>
#include <sstream>
#include <vector>

#include "commands.hpp"
#include "formpursuit/core/errors.hpp"
#include "formpursuit/io/report.hpp"
#include "formpursuit/batch/simulation_metrics.hpp"
#include "formpursuit/certify/robustness.hpp"
#include "formpursuit/loop/sampled_data.hpp"
#include "formpursuit/run/simulation.hpp"

namespace formpursuit::cli {
namespace {

struct SweepArguments {
  std::string scenario;
  std::string param;
  double from{0.0};
  double to{0.0};
  int count{0};
  bool simulate{false};
  std::string out;
};

/// The swept quantity: every w_i, one drone's w_i, mu_eta or mu_theta.
struct Parameter {
  enum class Kind { all_w, one_w, mu_eta, mu_theta, sample_period } kind{Kind::all_w};
  std::size_t drone{0};  ///< index into Scenario::drones for one_w
};

/// The parameter values of the sweep and the model they act on.
struct Point {
  std::vector<double> w;
  double mu_eta{0.0};
  double mu_theta{0.0};
};

Parameter parse_parameter(const std::string& name, const Scenario& scenario) {
  if (name == "w") return {Parameter::Kind::all_w};
  if (name == "mu_eta") return {Parameter::Kind::mu_eta};
  if (name == "mu_theta") return {Parameter::Kind::mu_theta};
  if (name == "T") return {Parameter::Kind::sample_period};
  if (name.rfind("w_", 0) == 0) {
    std::size_t used = 0;
    int id = 0;
    try {
      id = std::stoi(name.substr(2), &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used == 0 || used != name.size() - 2)
      throw UsageError("--param " + name + ": expected w_<id> with a drone id, e.g. w_1");
    const int index = scenario.index_of(id);
    if (index < 0) throw UsageError("--param " + name + ": no drone with id " + std::to_string(id) + " in the scenario");
    return {Parameter::Kind::one_w, static_cast<std::size_t>(index)};
  }
  throw UsageError("--param " + name +
                   ": unknown parameter; expected w_<id> (one drone), w (every drone), mu_eta, mu_theta, T");
}

Point point_at(const Parameter& p, const Scenario& scenario, double value) {
  Point pt{{}, scenario.gains.mu_eta, scenario.gains.mu_theta};
  for (const auto& d : scenario.drones) pt.w.push_back(d.w);
  switch (p.kind) {
    case Parameter::Kind::all_w:
      for (double& w : pt.w) w = value;
      break;
    case Parameter::Kind::one_w: pt.w[p.drone] = value; break;
    case Parameter::Kind::mu_eta: pt.mu_eta = value; break;
    case Parameter::Kind::mu_theta: pt.mu_theta = value; break;
    case Parameter::Kind::sample_period: break;  // handled by sampled_abscissa()
  }
  return pt;
}

std::string fmt(double v) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%12.6g", v);
  return buffer;
}

/// The contract's columns; for --param T the sampled loop's radii are appended (an extension,
/// after the contract's columns so that their positions do not move).
std::string csv_header(const Scenario& scenario, bool simulate, bool sampled) {
  std::string h = "value";
  for (const auto& d : scenario.drones) h += ",abscissa_" + std::to_string(d.id);
  h += ",network_abscissa,stable";
  if (simulate) h += ",final_error,settling_time,peak_u";
  if (sampled) {
    h += ",spectral_radius,consensus_radius,theta_radius";
    for (const auto& d : scenario.drones) h += ",radius_" + std::to_string(d.id);
  }
  return h + "\n";
}

void print_thresholds(const NetworkModel& model) {
  std::cout << "mu_theta: exact threshold mu_theta > " << model.mu_theta_threshold
            << " (sufficient bound 1/delta(L1) = " << model.mu_theta_bound << "); scenario mu_theta = "
            << model.scenario.gains.mu_theta << ", mu_eta = " << model.scenario.gains.mu_eta << "\n\n";
}

std::string right(const std::string& text, std::size_t width = 12) {
  return std::string(text.size() < width ? width - text.size() : 0, ' ') + text;
}

void print_table_header(const Scenario& scenario, bool simulate, bool sampled) {
  std::cout << right(sampled ? "T" : "value");
  const std::string prefix = sampled ? "radius_" : "abscissa_";
  for (const auto& d : scenario.drones) std::cout << ' ' << right(prefix + std::to_string(d.id));
  if (sampled) std::cout << ' ' << right("theta") << ' ' << right("consensus");
  std::cout << ' ' << right(sampled ? "rho" : "network") << "  stable";
  if (simulate) std::cout << ' ' << right("final_error") << "  " << right("settling_time") << ' ' << right("peak_u");
  std::cout << '\n';
}

/// --param T: the sampled loop's radii as equivalent continuous abscissae ln(rho) / T, so that
/// stable = (network < 0) = (rho < 1) as for the other parameters (docs/sampled-data.md).
NetworkAbscissa sampled_abscissa(const SampledStability& st) {
  const double T = st.T;
  NetworkAbscissa a;
  for (double r : st.drone_radius) a.drones.push_back(std::log(r) / T);
  a.theta_error = st.theta_radius > 0.0 ? std::log(st.theta_radius) / T : -INFINITY;
  a.consensus = st.consensus_radius > 0.0 ? std::log(st.consensus_radius) / T : -INFINITY;
  a.network = std::log(st.spectral_radius) / T;
  return a;
}

std::string short_number(double v) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.10g", v);
  return buffer;
}

/// true when v is zero or an integer multiple of T (to 1e-9 in the ratio), as simulate wants.
bool multiple_of(double v, double T) {
  const double r = v / T;
  return std::abs(r - std::round(r)) <= 1e-9 * std::max(1.0, r);
}

/// The swept values: --count equally spaced from --from to --to, both included.
std::vector<double> sweep_values(const SweepArguments& args) {
  std::vector<double> v;
  for (int k = 0; k < args.count; ++k)
    v.push_back(args.count == 1       ? args.from
                : k + 1 == args.count ? args.to
                                      : args.from + (args.to - args.from) * k / (args.count - 1));
  return v;
}

/// --param T: every T > 0; with --simulate every T must divide the scenario's dt and t_end.
void validate_periods(const Scenario& scenario, const std::vector<double>& values, bool simulate) {
  if (!std::all_of(values.begin(), values.end(), [](double T) { return std::isfinite(T) && T >= kMinSamplePeriod; }))
    throw UsageError("--param T: sample periods must be at least 1e-9 s (shorter ones round the radii to 1): "
                     "--from and --to must both be >= 1e-9");
  if (!simulate) return;
  const SimulationSettings& sim = scenario.simulation;
  for (double T : values)
    if (!multiple_of(sim.dt, T) || !multiple_of(sim.t_end, T))
      throw UsageError("--param T --simulate: T = " + short_number(T) + " does not divide the scenario's simulation dt (" +
                       short_number(sim.dt) + " s) and t_end (" + short_number(sim.t_end) +
                       " s); every output must be a sampling instant: choose --from/--to/--count so that it does");
}

int run_sweep(const SweepArguments& args) {
  const Scenario scenario = load_scenario_or_default(args.scenario);
  const Parameter param = parse_parameter(args.param, scenario);
  if (args.count < 1) throw UsageError("--count must be at least 1, got " + std::to_string(args.count));
  if (!std::isfinite(args.from) || !std::isfinite(args.to)) throw UsageError("--from and --to must be finite numbers");
  const bool sampled = param.kind == Parameter::Kind::sample_period;
  const std::vector<double> values = sweep_values(args);
  if (sampled) validate_periods(scenario, values, args.simulate);
  const NetworkModel model = prepare_network_model(scenario);
  std::optional<NetworkCertificate> cert;
  if (sampled) cert = certify_network(scenario);

  std::cout << "formpursuit sweep: scenario \"" << scenario.name << "\", " << args.param << " from " << args.from
            << " to " << args.to << " (" << args.count << (args.count == 1 ? " point" : " points")
            << (args.simulate ? ", with a simulation per point" : "") << ")\n";
  print_thresholds(model);
  if (sampled)
    std::cout << "T: sample period (model.md section 9); spectral radii of the sampled loop's blocks: radius_<id>\n"
                 "of drone <id>'s sampled Abar_ci(w_i), theta of the Euler theta error, consensus of I - T mu_eta L;\n"
                 "rho = the largest (neutral modes excluded), stable = rho < 1\n\n";
  print_table_header(scenario, args.simulate, sampled);
  std::ostringstream csv;
  csv << csv_header(scenario, args.simulate, sampled);
  int stable_points = 0;
  for (const double value : values) {
    const Point pt = point_at(param, scenario, value);
    std::optional<SampledStability> st;
    if (sampled) st = sampled_stability(scenario, *cert, value);
    const NetworkAbscissa a = sampled ? sampled_abscissa(*st) : network_abscissa(model, pt.w, pt.mu_eta, pt.mu_theta);
    stable_points += a.stable();
    csv << format_exact(value);
    std::cout << fmt(value);
    for (double d : a.drones) csv << ',' << format_exact(d);
    if (sampled) {
      for (double r : st->drone_radius) std::cout << ' ' << fmt(r);
      std::cout << ' ' << fmt(st->theta_radius) << ' ' << fmt(st->consensus_radius);
    } else
      for (double d : a.drones) std::cout << ' ' << fmt(d);
    csv << ',' << format_exact(a.network) << ',' << (a.stable() ? 1 : 0);
    std::cout << ' ' << fmt(sampled ? st->spectral_radius : a.network) << (a.stable() ? "     yes" : "      NO");
    if (args.simulate) {
      const SimulationMetrics m = sampled ? simulation_metrics(scenario, {}, value)
                                          : simulation_metrics(with_parameters(scenario, pt.w, pt.mu_eta, pt.mu_theta));
      csv << ',' << format_exact(m.final_error) << ',' << format_exact(m.settling_time) << ',' << format_exact(m.peak_u);
      std::cout << ' ' << fmt(m.final_error) << "  " << fmt(m.settling_time) << ' ' << fmt(m.peak_u);
    }
    if (sampled) {
      csv << ',' << format_exact(st->spectral_radius) << ',' << format_exact(st->consensus_radius) << ','
          << format_exact(st->theta_radius);
      for (double r : st->drone_radius) csv << ',' << format_exact(r);
    }
    csv << '\n';
    std::cout << '\n';
  }
  std::cout << "\nstable at " << stable_points << " of " << args.count << " points\n";
  if (sampled) {
    const double T_max = largest_stable_period(scenario, *cert);
    std::cout << "largest stable sample period: "
              << (std::isfinite(T_max) ? format_exact(T_max) + " s" : std::string("none found up to 100 s"))
              << " (the sampled loop is stable for every T below it)\n";
  }
  if (!args.out.empty()) {
    write_file_atomically(args.out, csv.str());
    std::cout << "sweep written to " << args.out << '\n';
  }
  return 0;
}

constexpr const char* kDescription =
    "Sweep one parameter over --count equally spaced values from --from to --to (both included) and\n"
    "report at each value every drone's abscissa of Abar_ci(w_i), the network abscissa (the largest of\n"
    "those, of the theta-error matrix I kron Ups - mu_theta L1 kron F Pi and of -mu_eta times the\n"
    "smallest nonzero real part of sigma(L)) and stable = (network abscissa < 0). The other parameters\n"
    "keep the scenario's values. The exact mu_theta threshold is printed next to the sufficient bound\n"
    "1/delta(L1).\n\n"
    "--param: w_<id> (one drone's w_i), w (every w_i set to the value), mu_eta, mu_theta, or T (the\n"
    "sample period of model.md section 9, T > 0: the table shows each drone's spectral radius of its\n"
    "sampled Abar_ci(w_i) and the sampled loop's rho, stable = rho < 1, and the summary the largest\n"
    "stable T; the CSV's abscissae are ln(radius) / T, so stable still means network < 0, and the radii\n"
    "are appended as spectral_radius,consensus_radius,theta_radius,radius_<id>...; with --simulate every\n"
    "T must divide the scenario's dt and t_end and each point runs simulate --sample-period T).\n"
    "See docs/sampled-data.md.\n"
    "--simulate: also simulate each point (the scenario's `simulation` block) and add final_error (max|e|\n"
    "at t_end), settling_time (inf if never within 1 %) and peak_u; nan where the simulator rejects the\n"
    "parameter value (e.g. an unstable theta-error matrix).\n\n"
    "Examples:\n"
    "  formpursuit sweep --param mu_theta --from 0 --to 2 --count 41 --out mu.csv\n"
    "  formpursuit sweep --param w_3 --from -3 --to 6 --count 10 --simulate\n"
    "  formpursuit sweep --param T --from 0.005 --to 0.035 --count 7\n\n"
    "CSV: value,abscissa_<id>...,network_abscissa,stable[,final_error,settling_time,peak_u]\n"
    "[,spectral_radius,consensus_radius,theta_radius,radius_<id>... (--param T only)]\n"
    "(stable is 1 or 0). See docs/robustness.md.";

}  // namespace

Action register_sweep(CLI::App& app) {
  auto a = std::make_shared<SweepArguments>();
  CLI::App* cmd = app.add_subcommand("sweep", kDescription);
  add_scenario_option(*cmd, a->scenario);
  cmd->add_option("--param", a->param, "parameter to sweep: w_<id>, w, mu_eta, mu_theta or T")->type_name("NAME")->required();
  cmd->add_option("--from", a->from, "first value")->type_name("A")->required();
  cmd->add_option("--to", a->to, "last value")->type_name("B")->required();
  cmd->add_option("--count,--points", a->count, "number of values (>= 1)")->type_name("K")->required();
  cmd->add_flag("--simulate", a->simulate, "also simulate every point: final_error, settling_time, peak_u");
  cmd->add_option("--out", a->out, "write the sweep as CSV")->type_name("FILE.csv");
  return [a] { return run_sweep(*a); };
}

}  // namespace formpursuit::cli
