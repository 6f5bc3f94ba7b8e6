// `formpursuit simulate`: integrate the networked closed loop, write the CSV trajectory and
// print the summary (docs/simulation.md).

#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>
#include <sstream>

#include "commands.hpp"
#include "formpursuit/certify/certification.hpp"
#include "formpursuit/loop/closed_loop_system.hpp"
#include "formpursuit/core/errors.hpp"
#include "formpursuit/core/interrupt.hpp"
#include "formpursuit/ode/integrate.hpp"
#include "formpursuit/core/output_file.hpp"
#include "formpursuit/io/system_export.hpp"
#include "formpursuit/run/simulation.hpp"

namespace formpursuit::cli {
namespace {

struct SimulateArguments {
  std::string scenario;
  double t_end{0.0}, dt{0.0}, rtol{0.0}, atol{0.0};
  std::string method{"auto"};
  std::string linear_solver{"klu"};
  std::string controller{"robust"};
  double sample_period{0.0};
  std::string coords{"physical"};
  bool verify{false};
  std::string drones_out;
  std::string out;
  std::string export_dir;
  bool force{false};
  std::string u_max;        ///< --u-max (text: "inf" switches the limits off)
  std::string anti_windup;  ///< --anti-windup
  ProgressFlags progress;
  // Which of the scenario's `simulation` settings the command line overrides.
  CLI::Option *t_end_opt{nullptr}, *dt_opt{nullptr}, *rtol_opt{nullptr}, *atol_opt{nullptr},
      *sample_opt{nullptr}, *drones_opt{nullptr}, *export_opt{nullptr}, *u_max_opt{nullptr}, *anti_windup_opt{nullptr};
};

/// Drone ids are ints (the scenario file's limit, scenario-format.md).
constexpr const char* kExpectedIds = "expected comma-separated drone ids (whole numbers 1 .. 2147483647) or 'none'";

/// "1,5,9" -> {1, 5, 9}; "none" -> {}.
std::vector<int> parse_drone_ids(const std::string& text) {
  std::vector<int> ids;
  if (text == "none") return ids;
  std::stringstream in(text);
  std::string item;
  while (std::getline(in, item, ',')) {
    std::size_t used = 0;
    int id = 0;
    try {
      id = std::stoi(item, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (item.empty() || used != item.size() || id <= 0)
      throw UsageError("--drones-out: " + std::string(kExpectedIds) + ", got '" + text + "'");
    ids.push_back(id);
  }
  if (ids.empty()) throw UsageError("--drones-out: " + std::string(kExpectedIds) + ", got ''");
  return ids;
}

SimulationOptions make_options(const SimulateArguments& a, const Scenario& scenario) {
  // Command-line values override the scenario's `simulation` block.
  SimulationOptions o = SimulationOptions::from_settings(scenario.simulation);
  if (a.t_end_opt->count()) o.t_end = a.t_end;
  if (a.dt_opt->count()) o.dt = a.dt;
  if (a.rtol_opt->count()) o.rtol = a.rtol;
  if (a.atol_opt->count()) o.atol = a.atol;
  o.method = parse_simulation_method(a.method).value_or(SimulationMethod::automatic);
  o.linear_solver = *parse_enum<LinearSolverKind>(a.linear_solver);  // checked against the same table
  if (o.linear_solver == LinearSolverKind::gmres && o.method == SimulationMethod::expm)
    throw UsageError("--linear-solver gmres is CVODE's; --method expm has no linear solver (use bdf, adams or auto)");
  o.coords = *parse_enum<Coordinates>(a.coords);
  o.controller = *parse_enum<Controller>(a.controller);
  o.verify = a.verify;
  o.force = a.force;
  if (a.drones_opt->count()) o.drones_out = parse_drone_ids(a.drones_out);
  o.csv_path = a.out;
  if (a.sample_opt->count() > 0) o.sample_period = a.sample_period;
  if (a.u_max_opt->count() > 0) {
    double u = 0.0;
    if (const auto why = option_text_violation(ranges::u_max, a.u_max, &u)) throw UsageError("--u-max: " + *why);
    o.u_max = u;
  }
  if (a.anti_windup_opt->count() > 0) o.anti_windup = *parse_enum<AntiWindup>(a.anti_windup);
  return o;
}

int run_simulate(const SimulateArguments& args) {
  const Scenario scenario = load_scenario_or_default(args.scenario);
  SimulationOptions options = make_options(args, scenario);
  std::optional<std::filesystem::path> export_dir;
  if (args.export_opt->count() > 0) {
    if (options.sample_period)
      throw UsageError("--export-system exports the continuous loop x' = A x; it does not combine with --sample-period");
    export_dir = prepare_export_dir(args.export_dir);
  }
  ProgressReporter progress(args.progress.mode(), "simulate", "s");
  options.progress = progress.callback();
  // SIGINT is polled at every output time, so an interrupted run removes its temporary CSV
  // instead of dying with it on disk.
  const InterruptGuard guard;
  options.cancelled = [&guard] { return guard.cancelled(); };
  const PreparedSimulation prepared = prepare_simulation(scenario, options);
  const SimulationSummary summary = simulate(scenario, prepared, options);
  progress.finish();
  if (summary.interrupted) {
    std::cerr << "\nerror: interrupted at t = " << summary.t_reached << " s; no CSV written\n";
    return 130;
  }
  print_summary(std::cout, summary);
  if (export_dir) {
    const ExportInfo info = export_system(scenario, prepared.system, options, *export_dir);
    std::cout << "export: " << args.export_dir << " (A.mtx " << info.dim << " x " << info.dim << ", " << info.nonzeros
              << " nonzeros; x0.txt; times.txt " << info.outputs << " times; "
              << (info.reference ? "reference.txt expm(A t) x0" : "no reference.txt: more than 3000 states") << ")\n";
  }
  return 0;
}

constexpr const char* kDescription =
    "Simulate the networked closed loop x' = A x of model.md section 5 (drones with the TRUE damping\n"
    "k_i* + w_i, pseudo position estimators eta_i, target estimators theta_i of the blind drones,\n"
    "IMC controllers z_i, and the exosystem that moves the target and the formation) from t = 0 to\n"
    "t_end, with outputs at t = 0, dt, 2 dt, ..., t_end.\n\n"
    "The summary (stdout) gives max|e| = max_i ||e_i||_inf at t = 0, its peak and final value, the\n"
    "settling time (first output after which max|e| stays <= 1 % of its t = 0 value), peak |u|, the\n"
    "consensus bias eta_i - p_i found at t_end against the predicted eta_c*, the network abscissa\n"
    "(the word 'unstable' when >= 0: some w_i lies outside its robustness set; the run still\n"
    "completes with exit 0 and shows the divergence), the integrator statistics and the wall time.\n\n"
    "Examples:\n"
    "  formpursuit simulate --out run.csv                  paper scenario, CSV of every drone\n"
    "  formpursuit simulate --verify                       compare CVODE with expm(A t) x0\n"
    "  formpursuit simulate --coords error --verify        integrate the error system (section 6)\n"    "  formpursuit simulate --sample-period 0.01 --verify  sampled-data law (CVODE per sample vs exact Ad^k)\n"
    "  formpursuit simulate big.json --drones-out 1,7 --out run.csv   only drones 1 and 7 in the CSV\n"
    "  formpursuit simulate --export-system sys/             also write A.mtx, x0.txt, times.txt, reference.txt\n\n"
    "Options override the scenario file's \"simulation\" block. See docs/simulation.md.";

}  // namespace

Action register_simulate(CLI::App& app) {
  auto a = std::make_shared<SimulateArguments>();
  CLI::App* cmd = app.add_subcommand("simulate", kDescription);
  add_scenario_option(*cmd, a->scenario);
  a->t_end_opt = cmd->add_option("--t-end", a->t_end, "final time in s, > 0 (default: the scenario's, 60 for the paper)")
                     ->type_name("S")
                     ->check(real_in(ranges::t_end));
  a->dt_opt = cmd->add_option("--dt", a->dt, "output interval in s, 0 < dt <= t_end; rows at k * dt (default: the scenario's, 0.05)")
                  ->type_name("S")
                  ->check(real_in(ranges::dt));
  a->rtol_opt = cmd->add_option("--rtol", a->rtol, "CVODE relative tolerance, >= 1e-15 (default: the scenario's, 1e-10)")
                    ->type_name("R")
                    ->check(real_in(ranges::rtol));
  a->atol_opt = cmd->add_option("--atol", a->atol, "CVODE absolute tolerance, > 0 (default: the scenario's, 1e-10)")
                    ->type_name("A")
                    ->check(real_in(ranges::atol));
  cmd->add_option("--method", a->method,
                  "integrator: bdf (CVODE BDF + Newton + KLU), adams (CVODE Adams-Moulton + Newton + KLU),\n"
                  "expm (exact dense propagator expm(A dt), up to 3000 states), auto (expm up to 100\n"
                  "states, where it is also the faster one, bdf above; with --sample-period: the exact\n"
                  "transition up to 1000 states, CVODE above)")
      ->type_name("METHOD")
      ->check(CLI::IsMember(enum_names<SimulationMethod>()))
      ->capture_default_str();
  cmd->add_option("--linear-solver", a->linear_solver,
                  "CVODE's Newton solver: klu (sparse LU of I - gamma A: no fill on acyclic graphs) or\n"
                  "gmres (Krylov, preconditioned by KLU on the drone-block lower triangular part: for\n"
                  "graphs with cycles, e.g. generate --undirected, where the LU fills); gmres makes\n"
                  "auto take CVODE BDF at every size")
      ->type_name("SOLVER")
      ->check(CLI::IsMember(enum_names<LinearSolverKind>()))
      ->capture_default_str();
  cmd->add_option("--controller", a->controller,
                  "robust: the IMC protocol of the paper; feedforward: the non-robust baseline of\n"
                  "model.md section 8 (physical coordinates only)")
      ->type_name("LAW")
      ->check(CLI::IsMember(enum_names<Controller>()))
      ->capture_default_str();
  a->sample_opt = cmd->add_option("--sample-period", a->sample_period,
                                  "sampled-data law with period T (model.md section 9: Euler estimators, ZOH IMC law,\n"
                                  "continuous drones under the held input); --method bdf/adams: CVODE re-initialised\n"
                                  "at every sample (sparse, any size), expm: the dense exact one-period transition\n"
                                  "(up to 3000 states), auto: expm up to 1000 states, bdf above; any --dt and --t-end:\n"
                                  "a row at t between samples is the physical state at t, with u the value held since\n"
                                  "the last sampling instant floor(t/T) T (u at t = kT is held over [kT, (k+1)T)); the\n"
                                  "summary's metrics use all rows; --verify compares with the exact sampled propagation")
                      ->type_name("T")
                      ->check(real_in(ranges::sample_period));
  cmd->add_option("--coords", a->coords,
                  "state coordinates integrated: physical (x, eta, theta, z, v0, h) or error (eta_tilde,\n"
                  "theta_tilde, delta_bar: model.md section 6); the CSV holds physical quantities either way")
      ->type_name("COORDS")
      ->check(CLI::IsMember(enum_names<Coordinates>()))
      ->capture_default_str();
  cmd->add_flag("--verify", a->verify,
                "also propagate exactly (x_{k+1} = expm(A dt) x_k, dense) and print the relative error\n"
                "max_k ||x_k - x_ref,k||_inf / max_k ||x_ref,k||_inf; with --coords error also compare with\n"
                "a run in physical coordinates");
  a->drones_opt = cmd->add_option("--drones-out", a->drones_out, "drones written to the CSV: ids like 1,5,9, or none")
                      ->type_name("IDS|none");
  cmd->add_option("--out", a->out,
                  "write the trajectory CSV here (t, then per drone p v u e eta rhat, then r0; %.17g);\n"
                  "without it only the summary is printed")
      ->type_name("FILE.csv");
  a->export_opt = cmd->add_option("--export-system", a->export_dir,
                                  "also write the run's closed loop into DIR (created if missing): A.mtx (Matrix Market,\n"
                                  "coordinate real general, 1-based, %.17g), x0.txt, times.txt (the output times) and,\n"
                                  "up to 3000 states, reference.txt (expm(A t_k) x0, one row per time); not with\n"
                                  "--sample-period")
                      ->type_name("DIR");
  a->u_max_opt = cmd->add_option("--u-max", a->u_max,
                                 "actuator limit in m/s^2 per axis, every drone (model.md section 12): the drone\n"
                                 "receives sat(u_i); overrides the file's limits.u_max and drones' u_max; inf: off.\n"
                                 "Continuous runs: CVODE with root functions at the kinks |u_ia| = u_max (physical\n"
                                 "coordinates, not --method expm); --sample-period: the held u(k) is clipped")
                     ->type_name("A")
                     ->check(real_in(ranges::u_max));
  a->anti_windup_opt = cmd->add_option("--anti-windup", a->anti_windup,
                                       "anti-windup of the IMC law under --u-max (docs/flight-loop.md): none, or observer\n"
                                       "(z_i' gains Lambda_i (sat(u_i) - u_i), Lambda_i placing eig(Gc - Lambda K) at the\n"
                                       "controller poles); overrides limits.anti_windup; continuous law only")
                           ->type_name("NAME")
                           ->check(CLI::IsMember(enum_names<AntiWindup>()));
  add_progress_flags(*cmd, a->progress);
  cmd->add_flag("--force", a->force,
                "run a design that is not certified (a failing nominal check of analyze: ARE residual,\n"
                "Theta, pole placement, Abar_ci(0), regulator or output residual, theta-error matrix),\n"
                "which is refused otherwise (exit 4); the summary then has a line 'certificate: UNCERTIFIED'");
  return [a] { return run_simulate(*a); };
}

}  // namespace formpursuit::cli
