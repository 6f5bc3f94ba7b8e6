// `formpursuit robust`: the robustness set W_i = { w : Abar_ci(w) Hurwitz } of every drone as
// a union of intervals, by the exact crossing method of docs/robustness.md.

#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>
#include <sstream>

#include "commands.hpp"
#include "formpursuit/core/errors.hpp"
#include "formpursuit/io/report.hpp"
#include "formpursuit/certify/robustness.hpp"

namespace formpursuit::cli {
namespace {

struct RobustArguments {
  std::string scenario;
  double w_min{-100.0};
  double w_max{100.0};
  std::string out;
  std::string curve;
  int curve_points{2001};
};

std::string fmt(const char* format, double v) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, format, v);
  return buffer;
}

std::string endpoint_text(double w, bool at_edge) {
  return fmt("%.12g", w) + (at_edge ? " (search edge)" : "");
}

void print_drone(std::ostream& out, const Drone& drone, const AbscissaEvaluator& ev, const RobustnessSet& set) {
  out << "drone " << drone.id << " (" << (drone.sees_target ? "seer" : "blind") << ", k* = " << drone.k_nominal
      << "): " << set.cuts.size() << " imaginary-axis crossings in range, " << set.intervals.size()
      << (set.intervals.size() == 1 ? " interval\n" : " intervals\n");
  for (const auto& iv : set.intervals) {
    std::string range = "[" + endpoint_text(iv.lo, iv.lo_at_edge) + ", " + endpoint_text(iv.hi, iv.hi_at_edge) + "]";
    if (range.size() < 56) range.resize(56, ' ');
    out << "  W_i  " << range << "  margin " << fmt("%-10.6g", iv.margin) << " at w = " << fmt("%.6g", iv.w_at_margin)
        << '\n';
  }
  if (set.intervals.empty()) out << "  W_i is empty in the search range\n";
  const double a = ev.abscissa(drone.w);
  const bool in_range = set.w_min <= drone.w && drone.w <= set.w_max;
  out << "  scenario w_i = " << drone.w
      << (set.contains(drone.w) ? " lies INSIDE W_i" : in_range ? " lies OUTSIDE W_i" : " lies outside the search range")
      << " (abscissa of Abar_ci(w_i) = " << fmt("%.6g", a) << ")\n\n";
}

std::string intervals_csv(const Scenario& scenario, const std::vector<RobustnessSet>& sets) {
  std::ostringstream csv;
  csv << "drone,w_lo,w_hi,margin,w_at_margin\n";
  for (std::size_t i = 0; i < sets.size(); ++i)
    for (const auto& iv : sets[i].intervals)
      csv << scenario.drones[i].id << ',' << format_exact(iv.lo) << ',' << format_exact(iv.hi) << ','
          << format_exact(iv.margin) << ',' << format_exact(iv.w_at_margin) << '\n';
  return csv.str();
}

std::string curve_csv(const NetworkModel& model, double lo, double hi, int points) {
  std::ostringstream csv;
  csv << 'w';
  for (const auto& d : model.scenario.drones) csv << ",abscissa_" << d.id;
  csv << '\n';
  for (int k = 0; k < points; ++k) {
    const double w = k + 1 == points ? hi : lo + (hi - lo) * k / (points - 1);
    csv << format_exact(w);
    for (const auto& ev : model.drones) csv << ',' << format_exact(ev.abscissa(w));
    csv << '\n';
  }
  return csv.str();
}

int run_robust(const RobustArguments& args) {
  if (args.curve_points < 2) throw UsageError("--curve-points must be at least 2, got " + std::to_string(args.curve_points));
  const Scenario scenario = load_scenario_or_default(args.scenario);
  const NetworkModel model = prepare_network_model(scenario);
  RobustnessOptions options;
  options.w_min = args.w_min;
  options.w_max = args.w_max;
  std::vector<RobustnessSet> sets;
  for (const auto& ev : model.drones) sets.push_back(robustness_set(ev, options));

  std::cout << "formpursuit robust: scenario \"" << scenario.name << "\", " << scenario.drones.size()
            << " drones, w searched in [" << args.w_min << ", " << args.w_max << "]\n"
            << "W_i = { w : Abar_ci(w) Hurwitz } with true damping k_i = k_i* + w; margin = max of -abscissa on "
               "the interval\n\n";
  for (std::size_t i = 0; i < sets.size(); ++i) print_drone(std::cout, scenario.drones[i], model.drones[i], sets[i]);
  if (!args.out.empty()) {
    write_file_atomically(args.out, intervals_csv(scenario, sets));
    std::cout << "intervals written to " << args.out << '\n';
  }
  if (!args.curve.empty()) {
    write_file_atomically(args.curve, curve_csv(model, args.w_min, args.w_max, args.curve_points));
    std::cout << "abscissa curve (" << args.curve_points << " points) written to " << args.curve << '\n';
  }
  return 0;
}

constexpr const char* kDescription =
    "Compute each drone's robustness set W_i = { w in [w-min, w-max] : Abar_ci(w) Hurwitz } (model.md\n"
    "section 6) as a union of intervals, by a method that cannot miss one, however thin: Abar_ci(w) =\n"
    "A0 + w E splits into three per-axis blocks; an eigenvalue reaches the imaginary axis only at the\n"
    "real generalised eigenvalues of (A0, -E) and of the Kronecker-sum pencil; between these cuts\n"
    "Hurwitz-ness is constant, so one test per piece decides it. Endpoints are polished to 1e-10;\n"
    "margin = the largest -abscissa on the interval. An interval cut by the search range ends at its\n"
    "edge (marked 'search edge'; W_i may continue beyond).\n\n"
    "Examples:\n"
    "  formpursuit robust                                   paper scenario, w in [-100, 100]\n"
    "  formpursuit robust --w-min -5 --w-max 5 --out W.csv --curve curve.csv\n\n"
    "CSV: drone,w_lo,w_hi,margin,w_at_margin (one row per interval); --curve: w,abscissa_<id>...\n"
    "See docs/robustness.md.";

}  // namespace

Action register_robust(CLI::App& app) {
  auto a = std::make_shared<RobustArguments>();
  CLI::App* cmd = app.add_subcommand("robust", kDescription);
  add_scenario_option(*cmd, a->scenario);
  cmd->add_option("--w-min", a->w_min, "lower edge of the w search range (default -100)")->type_name("LO");
  cmd->add_option("--w-max", a->w_max, "upper edge of the w search range (default 100)")->type_name("HI");
  cmd->add_option("--out", a->out, "write the intervals as CSV drone,w_lo,w_hi,margin,w_at_margin")->type_name("FILE.csv");
  cmd->add_option("--curve", a->curve, "write the abscissa of every Abar_ci(w) on a grid: w,abscissa_<id>...")
      ->type_name("FILE.csv");
  cmd->add_option("--curve-points", a->curve_points, "number of grid points of --curve (default 2001)")->type_name("K");
  return [a] { return run_robust(*a); };
}

}  // namespace formpursuit::cli
