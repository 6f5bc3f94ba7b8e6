// `formpursuit robust`: the robustness set W_i = { w : Abar_ci(w) Hurwitz } of every drone as
// a union of intervals, by the exact crossing method of docs/robustness.md.

#include <iostream>
#include <memory>

#include "commands.hpp"
#include "formpursuit/core/output_file.hpp"
#include "formpursuit/io/robust_report.hpp"

namespace formpursuit::cli {
namespace {

struct RobustArguments {
  std::string scenario;
  double w_min{-100.0};
  double w_max{100.0};
  std::string out;
  std::string curve;
  long long curve_points{2001};
  ProgressFlags progress;
};

int run_robust(const RobustArguments& args) {
  check_curve_points(args.curve_points);
  const Scenario scenario = load_scenario_or_default(args.scenario);
  RobustnessOptions options;
  options.w_min = args.w_min;
  options.w_max = args.w_max;
  ProgressReporter sets_progress(args.progress.mode(), "robust: W_i", "drones");
  const RobustAnalysis analysis = robust_analysis(scenario, options, sets_progress.callback());
  sets_progress.finish();
  write_robust_text(std::cout, scenario, analysis);
  if (!args.out.empty()) {
    write_file_atomically(args.out, robust_intervals_csv(scenario, analysis));
    std::cout << "intervals written to " << args.out << '\n';
  }
  if (!args.curve.empty()) {
    ProgressReporter curve_progress(args.progress.mode(), "robust: --curve", "points");
    const std::string curve = abscissa_curve_csv(scenario, analysis, args.curve_points, curve_progress.callback());
    curve_progress.finish();
    write_file_atomically(args.curve, curve);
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
  cmd->add_option("--w-min", a->w_min, "lower edge of the w search range (default -100)")->type_name("LO")->check(real_in(ranges::w_min));
  cmd->add_option("--w-max", a->w_max, "upper edge of the w search range (default 100)")->type_name("HI")->check(real_in(ranges::w_max));
  cmd->add_option("--out", a->out, "write the intervals as CSV drone,w_lo,w_hi,margin,w_at_margin")->type_name("FILE.csv");
  cmd->add_option("--curve", a->curve, "write the abscissa of every Abar_ci(w) on a grid: w,abscissa_<id>...")
      ->type_name("FILE.csv");
  cmd->add_option("--curve-points", a->curve_points, "number of grid points of --curve, 2 .. 10000000 (default 2001)")->type_name("K")->check(count_in(ranges::curve_points));
  add_progress_flags(*cmd, a->progress);
  return [a] { return run_robust(*a); };
}

}  // namespace formpursuit::cli
