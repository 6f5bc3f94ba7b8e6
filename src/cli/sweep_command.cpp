// `formpursuit sweep`: parse the options, run the library's sweep (formpursuit/batch/sweep.hpp:
// the per-drone and network abscissa along w_<id>, w, mu_eta, mu_theta, or the sampled loop's
// spectral radii along T, optionally with a simulation per point; the CSV appended as points
// finish, --resume, MPI ranks) and print the table and the summary.

#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>
#include <optional>

#include "commands.hpp"
#include "formpursuit/batch/sweep.hpp"
#include "formpursuit/core/errors.hpp"
#include "formpursuit/core/format.hpp"
#include "formpursuit/core/interrupt.hpp"
#include "formpursuit/model/input_limit.hpp"

namespace formpursuit::cli {
namespace {

struct SweepArguments {
  std::string scenario;
  std::string param;
  double from{0.0};
  double to{0.0};
  int count{0};
  std::string values;  ///< --values V1,V2,...: the values themselves instead of --from/--to/--count
  bool simulate{false};
  bool force{false};
  std::string anti_windup;  ///< --anti-windup NAME: overrides limits.anti_windup for the runs
  CLI::Option* anti_windup_opt{nullptr};
  std::string out;
  bool resume{false};
  ProgressFlags progress;
};

std::string fmt(double v) { return format_padded(v, 12); }

std::string right(const std::string& text, std::size_t width = 12) {
  return std::string(text.size() < width ? width - text.size() : 0, ' ') + text;
}

void print_table_header(const Scenario& scenario, bool simulate, bool sampled, bool switched) {
  std::cout << right(sampled ? "T" : "value");
  const std::string prefix = sampled ? "radius_" : "abscissa_";
  for (const auto& d : scenario.drones) std::cout << ' ' << right(prefix + std::to_string(d.id));
  if (sampled) std::cout << ' ' << right("theta") << ' ' << right("consensus");
  if (switched) std::cout << ' ' << right("rho_eta") << ' ' << right("rho_theta");
  std::cout << ' ' << right(sampled ? "rho" : "network") << "  stable";
  if (simulate) std::cout << ' ' << right("final_error") << "  " << right("settling_time") << ' ' << right("peak_u");
  std::cout << '\n';
}

void print_preamble(const SweepEvaluator& ev, const SweepArguments& args) {
  const NetworkModel& model = ev.model();
  std::cout << "formpursuit sweep: scenario \"" << escape_control(model.scenario.name) << "\", " << args.param;
  if (args.values.empty()) std::cout << " from " << args.from << " to " << args.to;
  else std::cout << " at the given values";
  std::cout << " (" << ev.points() << (ev.points() == 1 ? " point" : " points")
            << (args.simulate ? ", with a simulation per point" : "") << ")\n";
  std::cout << "mu_theta: exact threshold mu_theta > " << model.mu_theta_threshold
            << " (sufficient bound 1/delta(L1) = " << model.mu_theta_bound << "); scenario mu_theta = "
            << model.scenario.gains.mu_theta << ", mu_eta = " << model.scenario.gains.mu_eta << "\n\n";
  if (ev.sampled())
    std::cout << "T: sample period (model.md section 9); spectral radii of the sampled loop's blocks: radius_<id>\n"
                 "of drone <id>'s sampled Abar_ci(w_i), theta of the Euler theta error, consensus of I - T mu_eta L;\n"
                 "rho = the largest (neutral modes excluded), stable = rho < 1\n\n";
  if (ev.has_radii() && !ev.sampled())
    std::cout << args.param << ": the sampled law at the scenario's simulation.sample_period (docs/sampled-data.md\n"
                 "sections 5-7); rho = rho(T, d) of the delayed loop for delay, the lossless sampled loop's otherwise\n\n";
  if (ev.has_switched())
    std::cout << "period: the switching schedule rescaled to period P, every interval in proportion (docs/simulation.md);\n"
                 "rho_eta, rho_theta of the exact monodromy matrices over one period; network = the largest of the\n"
                 "drones' abscissae and ln(rho_eta) / P, ln(rho_theta) / P; stable = the switched swarm converges\n\n";
  if (ev.parameter().kind == SweepParameter::Kind::dwell)
    std::cout << "dwell: the random switching signal's dwell time (same seed, same graph sequence); no certificate\n"
                 "exists: network is the reference (mean) graph's, the same at every point; see the run's columns\n\n";
  print_table_header(model.scenario, args.simulate, ev.has_radii(), ev.has_switched());
}

/// One line of the table: the abscissae (for T the radii), the network's and the metrics.
void print_point(const SweepPoint& p) {
  std::cout << fmt(p.value);
  if (p.radii) {
    for (double r : p.radii->drones) std::cout << ' ' << fmt(r);
    std::cout << ' ' << fmt(p.radii->theta) << ' ' << fmt(p.radii->consensus);
  } else {
    for (double d : p.drone_abscissa) std::cout << ' ' << fmt(d);
  }
  if (p.switched) std::cout << ' ' << fmt(p.switched->rho_eta) << ' ' << fmt(p.switched->rho_theta);
  std::cout << ' ' << fmt(p.radii ? p.radii->spectral : p.network_abscissa) << (p.stable ? "     yes" : "      NO");
  if (const auto& m = p.simulation) std::cout << ' ' << fmt(m->final_error) << "  " << fmt(m->settling_time) << ' ' << fmt(m->peak_u);
  std::cout << '\n';
}

void print_summary(const SweepRun& run, const SweepArguments& args, const ChunkTransport* ranks) {
  std::cout << "\nstable at " << run.stable_points << " of " << run.batch.rows() << " points\n";
  if (const auto T_max = run.largest_stable_period)
    std::cout << "largest stable sample period: "
              << (std::isfinite(*T_max) ? format_exact(*T_max) + " s" : std::string("none found up to 100 s"))
              << " (the sampled loop is stable for every T below it)\n";
  if (ranks) std::cout << "MPI: " << ranks->size() << " ranks x 1 thread\n";
  if (!args.out.empty()) std::cout << "sweep written to " << args.out << '\n';
}

/// One process (SIGINT stops it with a file of complete rows, exit 130) or, under an MPI
/// launcher, rank r of P (rank 0 prints).
int run_points(const SweepEvaluator& ev, const SweepArguments& args, ChunkTransport* ranks) {
  SweepRunOptions o;
  o.out = args.out;
  o.resume = args.resume;
  o.transport = ranks;
  std::optional<InterruptGuard> guard;  // under MPI, Ctrl-C is the launcher's
  if (!ranks) guard.emplace();
  if (guard) o.cancelled = [&guard] { return guard->cancelled(); };
  ProgressReporter progress(ranks && ranks->rank() != 0 ? ProgressMode::never : args.progress.mode(), "sweep", "points");
  std::uint64_t shown = 0;
  o.on_start = [&] { print_preamble(ev, args); };
  o.on_point = [&](const SweepPoint& p) {
    progress.clear_line();  // the table row, not the progress line, goes on
    print_point(p);
    progress.update(static_cast<double>(++shown), static_cast<double>(ev.points()));
  };
  const SweepRun run = run_sweep(ev, o);
  progress.finish();
  if (!run.batch.root) return 0;
  if ((guard && guard->cancelled()) || !run.complete) {
    std::cout.flush();
    std::cerr << "\nerror: interrupted after " << run.batch.rows() << " of " << ev.points() << " points"
              << (args.out.empty() ? "" : "; " + args.out + " holds every finished row: complete it with --resume") << '\n';
    return 130;
  }
  print_summary(run, args, ranks);
  return 0;
}

/// --values "V1,V2,...": each a finite decimal number (the --from range's strict reading); for
/// --param u_max an actuator limit (ranges::u_max: > 0, `inf` for no limit, as --u-max reads it).
std::vector<double> parse_values(const std::string& text, const std::string& param) {
  const RealRange& range = param == "u_max" ? ranges::u_max : ranges::sweep_from;
  std::vector<double> values;
  if (text.empty()) return values;
  std::size_t k = 0;
  for (const std::string_view field : split_text(text, ',')) {
    double v = 0.0;
    if (const auto why = option_text_violation(range, field, &v))
      throw UsageError("--values: value " + std::to_string(++k) + ": " + *why);
    ++k;
    values.push_back(v);
  }
  return values;
}

int run_command(const SweepArguments& args) {
  require_resume_target(args.resume, args.out);
  Scenario scenario = load_scenario_or_default(args.scenario);
  if (args.anti_windup_opt->count() > 0) scenario = with_anti_windup(scenario, args.anti_windup, args.simulate, "--anti-windup");
  SweepSpec spec;
  spec.param = args.param;
  spec.from = args.from;
  spec.to = args.to;
  spec.count = args.count;
  spec.simulate = args.simulate;
  spec.force = args.force;
  spec.values = parse_values(args.values, args.param);
  const SweepEvaluator ev(scenario, spec);
  return run_with_ranks([&](ChunkTransport* ranks) { return run_points(ev, args, ranks); });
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
    "parameter value (e.g. an unstable theta-error matrix); then also converged (1/0) and rms_error.\n"
    "A base design that is not certified (analyze exit 4) is refused with exit 4, as by simulate, unless\n"
    "--force.\n"
    "--param loss, delay (whole numbers of samples), sigma_p: the sampled law's links.loss,\n"
    "links.delay_samples, noise.sigma_p at the scenario's simulation.sample_period (required); the radii\n"
    "columns are appended as for T (rho(T, d) for delay).\n"
    "--param period: a periodic switching schedule rescaled to this period, every switching time in\n"
    "proportion; each point certifies it exactly (rho_eta, rho_theta appended; network = the largest of the\n"
    "drones' abscissae and ln(rho) / P; stable = it converges). --param dwell: random switching's dwell time\n"
    "(needs --simulate: no certificate exists). Both design on the switching scenario's reference graph.\n"
    "--param tau: every drone's inner-loop lag in s (>= 0; model.md section 12); the abscissae are those\n"
    "of Abar_ci(w_i, tau), --simulate runs the lagged loop.\n"
    "--param u_max: every drone's actuator limit in m/s^2 per axis (> 0; --values also takes inf, no limit;\n"
    "model.md section 12); needs --simulate: each point runs simulate --u-max V (the file's limits.anti_windup\n"
    "applies, or --anti-windup's) and saturated_fraction is its share of saturated outputs; the abscissae and stable are the base\n"
    "scenario's linear certificate, the same at every point (a limit is not in it). See docs/flight-loop.md.\n"
    "--out is appended and flushed point by point: after Ctrl-C (exit 130) the file holds every finished\n"
    "point and --resume completes it without repeating or losing a row (the header and the first and\n"
    "last row are checked against these options). Under mpirun -n P the points are split across the\n"
    "ranks; rank 0 prints and writes the same bytes as one process.\n\n"
    "Examples:\n"
    "  formpursuit sweep --param mu_theta --from 0 --to 2 --count 41 --out mu.csv\n"
    "  formpursuit sweep --param w_3 --from -3 --to 6 --count 10 --simulate\n"
    "  formpursuit sweep --param T --from 0.005 --to 0.035 --count 7\n"
    "  formpursuit sweep --param mu_theta --values 0.4,0.5,1,20\n"
    "  formpursuit sweep links.json --param loss --from 0 --to 0.5 --count 6 --simulate   (sampled law)\n"
    "  formpursuit sweep joint.json --param period --from 1 --to 12 --count 12   (periodic switching)\n"
    "  formpursuit sweep --param u_max --values 20,50,200,inf --simulate   (actuator limits)\n"
    "  formpursuit sweep --param w_3 --from -3 --to 6 --count 10 --simulate --out w3.csv --resume\n\n"
    "CSV: value,abscissa_<id>...,network_abscissa,stable[,final_error,settling_time,peak_u,converged,rms_error,\n"
    "saturated_fraction][,spectral_radius,consensus_radius,theta_radius,radius_<id>... (--param T, loss, delay, sigma_p)]\n"
    "[,rho_eta,rho_theta (--param period)]\n"
    "(stable is 1 or 0). See docs/robustness.md.";

}  // namespace

Action register_sweep(CLI::App& app) {
  auto a = std::make_shared<SweepArguments>();
  CLI::App* cmd = app.add_subcommand("sweep", kDescription);
  add_scenario_option(*cmd, a->scenario);
  cmd->add_option("--param", a->param, "parameter to sweep: w_<id>, w, mu_eta, mu_theta, T, loss, delay, sigma_p, period, dwell, tau or u_max")->type_name("NAME")->required();
  CLI::Option* from = cmd->add_option("--from", a->from, "first value")->type_name("A")->check(real_in(ranges::sweep_from));
  CLI::Option* to = cmd->add_option("--to", a->to, "last value")->type_name("B")->check(real_in(ranges::sweep_to));
  CLI::Option* count = cmd->add_option("--count,--points", a->count, "number of values, 1 .. 1000000 (kMaxSweepPoints)")->type_name("K")->check(count_in(ranges::sweep_count));
  CLI::Option* values = cmd->add_option("--values", a->values,
                                        "the values themselves, comma separated (any finite numbers, in this order; "
                                        "for u_max also inf), instead of --from/--to/--count")->type_name("V1,V2,...");
  // Either the grid (all three of --from, --to, --count) or --values.
  values->excludes(from)->excludes(to)->excludes(count);
  cmd->callback([a, from, to, count, values] {
    if (values->count() == 0 && (from->count() == 0 || to->count() == 0 || count->count() == 0))
      throw CLI::RequiredError("--from, --to and --count (or --values)");
    if (values->count() > 0 && a->values.empty()) throw CLI::ValidationError("--values", "expected at least one value");
  });
  cmd->add_flag("--simulate", a->simulate, "also simulate every point: final_error, settling_time, peak_u, converged, rms_error");
  cmd->add_flag("--force", a->force,
                "with --simulate: run a design that is not certified (refused otherwise, exit 4), and simulate "
                "points whose design is not certified");
  a->anti_windup_opt = cmd->add_option("--anti-windup", a->anti_windup,
                  "with --simulate: the runs' anti-windup scheme (none or observer), overriding limits.anti_windup "
                  "(docs/flight-loop.md)")
      ->type_name("NAME");
  cmd->add_option("--out", a->out, "write the sweep as CSV")->type_name("FILE.csv");
  cmd->add_flag("--resume", a->resume, "complete an interrupted --out file instead of starting over");
  add_progress_flags(*cmd, a->progress);
  return [a] { return run_command(*a); };
}

}  // namespace formpursuit::cli
