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
#include "formpursuit/run/simulate_request.hpp"
#include "formpursuit/model/switch_seed.hpp"
#include "formpursuit/run/simulation.hpp"

namespace formpursuit::cli {
namespace {

struct SimulateArguments {
  std::string scenario;
  double t_end{0.0}, dt{0.0}, rtol{0.0}, atol{0.0};
  std::string method{"auto"};
  std::string linear_solver{"klu"};
  std::string klu_ordering{"colamd"};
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
  // Unreliable links and sensor noise of the sampled law (override the file's blocks).
  double loss{0.0}, noise_p{0.0}, noise_v{0.0};
  std::string loss_policy{"omit"};
  long delay_samples{0};
  std::uint64_t link_seed{1}, noise_seed{1};
  std::uint64_t switch_seed{1};
  ProgressFlags progress;
  // Which of the scenario's `simulation` settings the command line overrides.
  CLI::Option *t_end_opt{nullptr}, *dt_opt{nullptr}, *rtol_opt{nullptr}, *atol_opt{nullptr},
      *sample_opt{nullptr}, *drones_opt{nullptr}, *export_opt{nullptr}, *switch_seed_opt{nullptr};
  CLI::Option *loss_opt{nullptr}, *policy_opt{nullptr}, *delay_opt{nullptr}, *link_seed_opt{nullptr}, *noise_p_opt{nullptr},
      *noise_v_opt{nullptr}, *noise_seed_opt{nullptr};
  CLI::Option *u_max_opt{nullptr}, *anti_windup_opt{nullptr};
  double tau{0.0};  ///< --tau
  CLI::Option* tau_opt{nullptr};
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

/// The command line as the library's SimulateRequest (run/simulate_request.hpp: the one
/// builder of SimulationOptions, shared with the Python module).
SimulationOptions make_options(const SimulateArguments& a, const Scenario& scenario) {
  SimulateRequest r;
  if (a.t_end_opt->count()) r.t_end = a.t_end;
  if (a.dt_opt->count()) r.dt = a.dt;
  if (a.rtol_opt->count()) r.rtol = a.rtol;
  if (a.atol_opt->count()) r.atol = a.atol;
  r.method = a.method;
  r.linear_solver = a.linear_solver;
  r.klu_ordering = a.klu_ordering;
  r.coords = a.coords;
  r.controller = a.controller;
  r.verify = a.verify;
  r.force = a.force;
  if (a.drones_opt->count()) r.drones_out = parse_drone_ids(a.drones_out);
  r.out = a.out;
  if (a.sample_opt->count() > 0) r.sample_period = a.sample_period;
  r.export_system = a.export_opt->count() > 0;
  if (a.loss_opt->count()) r.loss = a.loss;
  if (a.policy_opt->count()) r.loss_policy = a.loss_policy;
  if (a.delay_opt->count()) r.delay_samples = a.delay_samples;
  if (a.link_seed_opt->count()) r.link_seed = a.link_seed;
  if (a.noise_p_opt->count()) r.noise_p = a.noise_p;
  if (a.noise_v_opt->count()) r.noise_v = a.noise_v;
  if (a.noise_seed_opt->count()) r.noise_seed = a.noise_seed;
  if (a.u_max_opt->count() > 0) {  // text: "inf" switches the limits off
    double u = 0.0;
    if (const auto why = option_text_violation(ranges::u_max, a.u_max, &u)) throw UsageError("--u-max: " + *why);
    r.u_max = u;
  }
  if (a.anti_windup_opt->count() > 0) r.anti_windup = a.anti_windup;
  if (a.tau_opt->count() > 0) r.tau = a.tau;
  return simulation_options(scenario, r, OptionSpelling::command_line);
}

int run_simulate(const SimulateArguments& args) {
  // Shared with the loop (prepare_simulation holds it, no copy: a generated drone's scenario
  // data is about 1 kB, docs/performance.md section 15).
  std::shared_ptr<const Scenario> shared = std::make_shared<const Scenario>(load_scenario_or_default(args.scenario));
  if (args.switch_seed_opt->count() > 0)
    shared = std::make_shared<const Scenario>(with_switch_seed(*shared, args.switch_seed));
  const Scenario& scenario = *shared;
  SimulationOptions options = make_options(args, scenario);
  std::optional<std::filesystem::path> export_dir;
  if (args.export_opt->count() > 0) {
    if (scenario.switching)
      throw UsageError("--export-system exports one constant loop x' = A x; a switching scenario has one per graph");
    export_dir = prepare_export_dir(args.export_dir);
  }
  ProgressReporter progress(args.progress.mode(), "simulate", "s");
  options.progress = progress.callback();
  // SIGINT is polled at every output time, so an interrupted run removes its temporary CSV
  // instead of dying with it on disk.
  const InterruptGuard guard;
  options.cancelled = [&guard] { return guard.cancelled(); };
  const PreparedSimulation prepared = prepare_simulation(shared, options);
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
                  "expm (exact propagator expm(A dt) on the loop's block structure, up to 3000 states),\n"
                  "auto (expm up to 300 states, where it is also the faster one, bdf above; with\n"
                  "--sample-period: the exact\n"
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
  cmd->add_option("--klu-ordering", a->klu_ordering,
                  "KLU's fill-reducing ordering of I - gamma A: colamd (SUNDIALS' default) or amd,\n"
                  "whose analysis workspace is about 4x smaller (the run's peak may then be the\n"
                  "factorisation: docs/performance.md section 15) but which pivots differently: the\n"
                  "trajectory changes in the last digits, within the integrator's tolerance")
      ->type_name("ORDERING")
      ->check(CLI::IsMember(enum_names<KluOrdering>()))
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
                  "write the trajectory CSV here (t, then per drone p v u e eta rhat, then r0; shortest round-trip numbers);\n"
                  "without it only the summary is printed")
      ->type_name("FILE.csv");
  a->switch_seed_opt = cmd->add_option("--switch-seed", a->switch_seed,
                                       "seed of the scenario's random switching signal (switching.random.seed;\n"
                                       "model.md section 10); only for a scenario with random switching")
                           ->type_name("S");
  a->export_opt = cmd->add_option("--export-system", a->export_dir,
                                  "also write the run's closed loop into DIR (created if missing): A.mtx (Matrix Market,\n"
                                  "coordinate real general, 1-based, round-trip numbers), x0.txt, times.txt (the output times) and,\n"
                                  "up to 3000 states, reference.txt (expm(A t_k) x0, one row per time); not with\n"
                                  "--sample-period")
                      ->type_name("DIR");
  a->u_max_opt = cmd->add_option("--u-max", a->u_max,
                                 "actuator limit in m/s^2 per axis, every drone (model.md section 12): the drone\n"
                                 "receives sat(u_i); overrides the file's limits.u_max and drones' u_max; inf: off.\n"
                                 "Continuous runs: CVODE with root functions at the kinks |u_ia| = u_max (physical\n"
                                 "coordinates, not --method expm); --sample-period: the held u(k) is clipped (also\n"
                                 "with --loss / --noise-p / --noise-v: the exact sampled propagator clips it)")
                     ->type_name("A")
                     ->check(real_in(ranges::u_max));
  a->anti_windup_opt = cmd->add_option("--anti-windup", a->anti_windup,
                                       "anti-windup of the IMC law under --u-max (docs/flight-loop.md): none, or observer\n"
                                       "(z_i' gains Lambda_i (sat(u_i) - u_i), Lambda_i placing eig(Gc - Lambda K) at the\n"
                                       "controller poles; --sample-period: z_i(k+1) gains Lambda_d (sat(u(k)) - u(k)), the\n"
                                       "ZOH of Lambda_i); overrides limits.anti_windup")
                           ->type_name("NAME")
                           ->check(CLI::IsMember(enum_names<AntiWindup>()));
  a->tau_opt = cmd->add_option("--tau", a->tau,
                               "inner-loop lag in s, every drone (model.md section 12): tau a_i' = sat(u_i) - a_i,\n"
                               "v_i' = -k_i v_i + a_i (3 more states per drone); overrides the file's inner_loop.tau\n"
                               "and drones' tau; 0: off")
                   ->type_name("S")
                   ->check(real_in(ranges::tau));
  a->loss_opt = cmd->add_option("--loss", a->loss,
                                "sampled law: probability in [0, 1] that a link's message is lost at a sample (Bernoulli,\n"
                                "U(seed, k, 1 + e, 0) < P for link e; model.md section 11); overrides links.loss")
                    ->type_name("P")
                    ->check(real_in(ranges::loss));
  a->policy_opt = cmd->add_option("--loss-policy", a->loss_policy,
                                  "on loss: omit (leave the neighbour's term out) or hold (use its last delivered message)")
                      ->type_name("omit|hold")
                      ->check(CLI::IsMember(enum_names<LossPolicy>()));
  a->delay_opt = cmd->add_option("--delay-samples", a->delay_samples,
                                 "every message arrives D samples late (0 .. 10000); overrides links.delay_samples")
                     ->type_name("D")
                     ->check(count_in(ranges::delay_samples));
  a->link_seed_opt = cmd->add_option("--link-seed", a->link_seed, "seed of the link losses, 0 .. 2^64 - 1 (links.seed, default 1)")
                         ->type_name("S")
                         ->check(count_in(ranges::link_seed));
  a->noise_p_opt = cmd->add_option("--noise-p", a->noise_p,
                                   "sampled law: N(0, SIGMA^2) noise per axis and sample on every relative-position\n"
                                   "measurement (p_j - p_i of each link, p_i - r0 of each seer), m; overrides noise.sigma_p")
                       ->type_name("SIGMA")
                       ->check(real_in(ranges::sigma_p));
  a->noise_v_opt = cmd->add_option("--noise-v", a->noise_v,
                                   "sampled law: N(0, SIGMA^2) noise per axis and sample on each drone's own velocity, m/s")
                       ->type_name("SIGMA")
                       ->check(real_in(ranges::sigma_v));
  a->noise_seed_opt = cmd->add_option("--noise-seed", a->noise_seed, "seed of the sensor noise, 0 .. 2^64 - 1 (noise.seed, default 1)")
                          ->type_name("S")
                          ->check(count_in(ranges::noise_seed));
  add_progress_flags(*cmd, a->progress);
  cmd->add_flag("--force", a->force,
                "run a design that is not certified (a failing nominal check of analyze: ARE residual,\n"
                "Theta, pole placement, Abar_ci(0), regulator or output residual, theta-error matrix),\n"
                "which is refused otherwise (exit 4); the summary then has a line 'certificate: UNCERTIFIED'");
  return [a] { return run_simulate(*a); };
}

}  // namespace formpursuit::cli
