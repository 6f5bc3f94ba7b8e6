#pragma once
/// @file
/// Simulation: one run of a scenario's closed loop (design -> ClosedLoopSystem -> integrate),
/// its CSV trajectory and the summary of the `simulate` command (docs/interface.md).
///
/// Definitions (the contract's): max|e|(t) = max_i ||e_i(t)||_inf; settling time = the first
/// output time after which max|e| stays <= 1 % of max|e|(0); relative error of a trajectory
/// x against a reference = max_k ||x_k - xref_k||_inf / max_k ||xref_k||_inf, in physical
/// coordinates.

#include <Eigen/Dense>
#include <array>
#include <functional>
#include <iosfwd>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "formpursuit/certify/certification.hpp"
#include "formpursuit/loop/closed_loop_system.hpp"
#include "formpursuit/loop/switched_loop.hpp"
#include "formpursuit/ode/integrate.hpp"
#include "formpursuit/model/scenario.hpp"
#include "formpursuit/run/output_sink.hpp"
#include "formpursuit/run/run_metrics.hpp"

namespace formpursuit {

/// `--method`: auto (expm for small systems, bdf above: SimulationOptions::auto_expm_states
/// and auto_sampled_exact_states), expm (the exact propagator: structured, ode/
/// structured_propagator.hpp; sampled: dense), bdf, adams (CVODE).
enum class SimulationMethod { automatic, expm, bdf, adams };

/// "auto", "expm", "bdf", "adams".
inline constexpr std::array<EnumName<SimulationMethod>, 4> kSimulationMethodNames{
    {{SimulationMethod::automatic, "auto"}, {SimulationMethod::expm, "expm"}, {SimulationMethod::bdf, "bdf"},
     {SimulationMethod::adams, "adams"}}};
constexpr const auto& enum_table(SimulationMethod) { return kSimulationMethodNames; }

std::string_view to_string(SimulationMethod method);
/// The inverse of to_string; nullopt for anything else.
std::optional<SimulationMethod> parse_simulation_method(std::string_view name);

/// `--klu-ordering`: the fill-reducing ordering of KLU's symbolic analysis of M = I - gamma A
/// (CvodeOptions::klu_ordering). colamd is SUNDIALS' default and the runs' bytes before the
/// option existed; amd needs far less memory in the analysis (nnz(M) + 1 integers instead of
/// COLAMD's ~ 2.2 nnz(M) + 10 n words: 1.4 instead of 5.9 kB per generated drone) but pivots
/// differently, so the trajectories differ in the last bits (to the integrator's tolerance).
enum class KluOrdering { colamd, amd };

/// "colamd", "amd".
inline constexpr std::array<EnumName<KluOrdering>, 2> kKluOrderingNames{
    {{KluOrdering::colamd, "colamd"}, {KluOrdering::amd, "amd"}}};
constexpr const auto& enum_table(KluOrdering) { return kKluOrderingNames; }

/// Everything one run needs besides the scenario. Defaults are the contract's.
struct SimulationOptions {
  double t_end{60.0};  ///< s, >= 0
  double dt{0.05};     ///< output interval, s, > 0
  double rtol{1e-10};  ///< CVODE relative tolerance, > 0
  double atol{1e-10};  ///< CVODE absolute tolerance, > 0
  SimulationMethod method{SimulationMethod::automatic};
  /// CVODE's linear solver (`--linear-solver`): KLU on all of I - gamma A, or GMRES with the
  /// drone-block preconditioner (for networks with cycles, where KLU fills). gmres makes
  /// `auto` take CVODE (BDF) at every size.
  LinearSolverKind linear_solver{LinearSolverKind::klu};
  /// KLU's ordering (`--klu-ordering`; every CVODE run with KLU: continuous, sampled,
  /// saturated, switched). The default is today's bytes.
  KluOrdering klu_ordering{KluOrdering::colamd};
  Coordinates coords{Coordinates::physical};
  /// The law in the loop (`--controller`); feedforward = the baseline of model.md section 8.
  Controller controller{Controller::robust};
  /// `--sample-period T`: the sampled-data law of model.md section 9 (sampled_data.hpp); dt
  /// and t_end are free (a row between samples: the state under the held input). method auto /
  /// bdf / adams: CVODE re-initialised at every sample (sparse, any size); expm: the dense
  /// exact one-period transition Ad (and expm(Ac tau) between samples).
  std::optional<double> sample_period;
  /// Unreliable links and sensor noise of the sampled law (model.md sections 11-12;
  /// loop/unreliable_links.hpp). nullopt = the scenario's `links` / `noise` block (if any);
  /// the command line merges its --loss ... --noise-seed over the block into these. Either
  /// needs sample_period (ScenarioError naming the file's block, UsageError for options) and
  /// the exact sampled propagator (--method expm, or auto up to auto_sampled_exact_states).
  std::optional<LinkSettings> links;
  std::optional<NoiseSettings> noise;
  /// Compare with the exact solution expm(A t) x0 (physical coordinates) at every output;
  /// with sample_period, with the exact sampled propagation Ad^k x0 instead.
  bool verify{false};
  /// `--method auto` on the continuous loop: the exact propagator (expm, the structured one)
  /// up to this many states, CVODE BDF above. The measured crossover (docs/performance.md
  /// section 11) is ~360 states (10 generated drones) at the default rtol 1e-10, where CVODE
  /// needs twice the steps of 1e-8; the paper's 144 states run 6x faster exactly than by CVODE.
  Eigen::Index auto_expm_states{300};
  /// `--method auto` with sample_period: the dense exact sampled transition up to this many
  /// states, CVODE re-initialised at every sample above (docs/sampled-data.md, measured).
  Eigen::Index auto_sampled_exact_states{1000};
  /// Largest physical state dimension --verify and --method expm accept (dense n x n; also
  /// with sample_period, where the CVODE sampled integrator itself has no limit).
  Eigen::Index dense_limit{3000};
  /// Threads for the per-drone certification (certify_network); 0 = every core. Callers that
  /// already run simulations in parallel (Monte Carlo) pass 1 so as not to oversubscribe.
  unsigned threads{0};
  /// Drone ids written to the CSV (ascending order is restored); nullopt = all, {} = none.
  std::optional<std::vector<int>> drones_out;
  /// CSV destination; empty = none. Written to a temporary file beside it, then renamed.
  std::string csv_path;
  /// The run stops (and reports `diverged`) once ||x(t)||_inf exceeds divergence_growth *
  /// max(1, ||x(0)||_inf). Why stop: the estimators form differences of the diverging
  /// positions (eta_j - p_j), whose rounding (eps ||x||) soon exceeds what rtol asks of the
  /// bounded states (rtol |r0|), and CVODE would then shrink its step without end. A
  /// million-fold growth is an unambiguous divergence and keeps eps ||x|| below 1e-10 |x(0)|.
  double divergence_growth{1e6};
  /// Called at every output time (t, t_end); for a progress display.
  std::function<void(double, double)> progress;
  /// Polled at every output time; true stops the run (no CSV is left behind).
  std::function<bool()> cancelled;
  /// `--force`: run a design that is not certified (NetworkCertificate::certified() false:
  /// a failing nominal check); the summary then says UNCERTIFIED. Without it
  /// prepare_simulation refuses such a design (DesignError, exit 4).
  bool force{false};
  /// `--u-max A`: every drone's actuator limit (m/s^2 per axis, model.md section 12,
  /// loop/saturation.hpp), overriding the file's `limits.u_max` and every drone's `u_max`;
  /// +inf switches the limits off. nullopt: the file's.
  std::optional<double> u_max;
  /// `--anti-windup`: overrides the file's `limits.anti_windup`.
  std::optional<AntiWindup> anti_windup;
  /// `--tau S`: every drone's inner-loop lag (s, model.md section 12, model/lag.hpp),
  /// overriding the file's `inner_loop.tau` and every drone's `tau`; 0 switches the lag off.
  /// nullopt: the file's.
  std::optional<double> tau;

  /// The scenario's `simulation` block as options (everything else at its default;
  /// sample_period from `simulation.sample_period`).
  static SimulationOptions from_settings(const SimulationSettings& settings);
};

/// --verify's findings.
struct VerificationResult {
  double relative_error{0.0};        ///< the contract's relative error vs expm (physical; sampled: vs Ad^k x0)
  double reference_max_norm{0.0};    ///< max_k ||xref_k||_inf
  double max_abs_e_vs_exact{0.0};    ///< max over times and drones of ||e_i - e_i,exact||_inf (m)
  /// --coords error only: the same run in physical coordinates (same integrator settings),
  /// compared with the error-coordinate run mapped back to physical quantities.
  std::optional<double> max_abs_e_vs_physical_run;   ///< m
  std::optional<double> relative_error_vs_physical_run;
};

struct SimulationSummary {
  std::string scenario;
  std::size_t drones{0};
  std::size_t seers{0};
  Eigen::Index state_dim{0};
  Coordinates coords{Coordinates::physical};
  Controller controller{Controller::robust};
  std::optional<double> sample_period;           ///< s, the sampled-data law's T
  std::optional<double> sampled_spectral_radius; ///< of the sampled loop (sampled_stability())
  std::string integrator;  ///< "cvode-bdf", "cvode-adams", "expm", "sampled-cvode-bdf", "sampled-cvode-adams", "sampled-exact"; CVODE ones end in "-gmres" with that solver
  double rtol{0.0}, atol{0.0}, dt{0.0}, t_end{0.0};
  std::size_t outputs{0};     ///< rows computed (and written)
  double t_reached{0.0};      ///< last output time computed
  double initial_error{0.0};
  double final_error{0.0};
  double peak_error{0.0};
  double peak_time{0.0};
  /// s; +inf when max|e| is above 1 % of its t = 0 value at the last output (or the run
  /// diverged or was interrupted): the same convention as the sweep and Monte-Carlo columns.
  double settling_time{std::numeric_limits<double>::infinity()};
  double peak_u{0.0};               ///< max over time and drones of ||u_i||_inf
  RunMetrics metrics;               ///< converged, rms_error (run/run_metrics.hpp)
  std::optional<LinkSettings> links;   ///< the run's unreliable links (sampled law), if any
  std::optional<NoiseSettings> noise;  ///< the run's sensor noise (sampled law), if any
  std::vector<int> ids;                 ///< drone ids (ascending), for bias_found
  std::vector<Eigen::Vector3d> bias_found;  ///< eta_i - p_i at the last output
  Eigen::Vector3d bias_predicted{Eigen::Vector3d::Zero()};  ///< eta_c*
  double bias_deviation{0.0};           ///< max_i ||bias_found_i - eta_c*||_inf
  /// certify_network's; for the feedforward baseline feedforward_abscissa() instead.
  double network_abscissa{0.0};
  bool unstable{false};                 ///< network_abscissa >= 0 (sampled: spectral radius >= 1)
  bool diverged{false};                 ///< stopped at divergence_growth, or the integrator gave up on an unstable network
  std::string integrator_failure;       ///< CVODE's message when it gave up on an unstable network
  bool interrupted{false};              ///< stopped by `cancelled`
  IntegratorStatistics stats;
  double wall_seconds{0.0};
  double integration_seconds{0.0};
  std::optional<VerificationResult> verification;
  std::string csv_path;                 ///< written file, empty if none
  std::size_t csv_drones{0};
  /// The certificate's verdict (NetworkCertificate::certified()): false only for a run forced
  /// through (`--force`); the summary text then has a line `certificate: UNCERTIFIED ...`.
  bool certified{true};
  std::vector<std::string> nominal_failures;  ///< the failing nominal checks (empty when certified)
  /// Actuator limits (model.md section 12): every drone's u_max, empty when none is finite
  /// (the run is then the linear loop, bit for bit). The share of output times at which some
  /// axis's commanded |u_ia| >= u_max_i is metrics.saturated_fraction (0 without limits).
  std::vector<double> input_limits;
  AntiWindup anti_windup{AntiWindup::none};
  /// Inner-loop lags (model.md section 12): every drone's tau_i, empty when none is > 0 (the
  /// run is then the lag-free loop, bit for bit).
  std::vector<double> lags;
  /// The last output time at which some axis was saturated; nullopt if none (or without limits).
  std::optional<double> last_saturation_time;
  /// Switching topologies (model.md section 10): Switching::describe(), empty for a fixed graph.
  std::string switching;
  std::size_t switches{0};  ///< switching instants in (0, t_end]
  /// Periodic schedules: the exact certificate's radii and verdict (certify/switched.hpp).
  std::optional<PeriodicCertificate> switched_certificate;
  /// false when no eta_c* can be predicted (random switching, or a union without spanning tree).
  bool bias_predicted_known{true};
};

/// The stages a run consumes, each computed once and handed on: the certificate (network
/// facts, design, network abscissa, eta_c*) and the loop assembled from it in the run's
/// coordinates and law. The loop shares the certificate's graph and design (one design in the
/// process, never null) and the run's scenario. The certificate is certify_network's less the
/// per-drone matrices no run reads (drones[i].regulator.X, Z, Xa, eigenvalues_nominal and
/// eigenvalues are empty; the residuals, solvability, abscissas and placement errors stay, so
/// the verdict is the same): at scale they are ~2.5 kB per drone.
struct PreparedSimulation {
  std::shared_ptr<const NetworkCertificate> certificate;
  /// The reference loop (model/switching.hpp reference_scenario: layout, outputs, x(0)); with
  /// switching also `switched`, the loop on every graph, which the run integrates.
  ClosedLoopSystem system;
  double preparation_seconds{0.0};  ///< wall time of the stages computed here (part of the summary's)
  std::shared_ptr<const SwitchedLoop> switched;  ///< null for a fixed graph
};

/// Validates the options, certifies (certify_network with options.threads) and assembles the loop.
/// @throws UsageError for invalid options (see simulate).
/// @throws DesignError (require_certified) if the design is not certified and not options.force.
/// @throws ScenarioError / DesignError from the design (invalid poles, failed assumptions).
/// @throws NumericalError (error coordinates) if a regulator equation is singular.
PreparedSimulation prepare_simulation(const Scenario& scenario, const SimulationOptions& options);

/// The same on a shared scenario: the loop holds `scenario` itself (or, with --tau, the lagged
/// one), not a copy; run it with simulate(*scenario, prepared, options).
/// @throws std::invalid_argument for a null scenario; otherwise as above.
PreparedSimulation prepare_simulation(std::shared_ptr<const Scenario> scenario, const SimulationOptions& options);

/// The same from an existing certificate of `scenario` (not certified again).
/// @throws as the overload above, less the certification's.
PreparedSimulation prepare_simulation(const Scenario& scenario, NetworkCertificate certificate,
                                      const SimulationOptions& options);

/// Runs the prepared loop: integration over output_times(t_end, dt), every output row to
/// `sink` (whose drones are options.drones_out), the metrics and the summary. The summary's
/// csv fields are left empty (the sink is the caller's). A trajectory that diverges (w_i
/// outside its robustness set) is a finding, not an error: the run stops at
/// divergence_growth, or where CVODE gives up on a network whose abscissa is >= 0, and the
/// summary says so.
/// @throws std::invalid_argument if `prepared` was assembled for other coordinates or law.
/// @throws UsageError for --verify or expm on a system larger than dense_limit.
/// @throws NumericalError if the integrator fails on a stable network.
/// @throws std::runtime_error from the sink (the CSV cannot be written; no partial file is left).
SimulationSummary simulate(const Scenario& scenario, const PreparedSimulation& prepared,
                           const SimulationOptions& options, OutputSink& sink);

/// As above with the sink of the options: CsvSink(options.csv_path), or MetricsOnlySink when
/// csv_path is empty; the summary's csv fields are set once the file is in place.
SimulationSummary simulate(const Scenario& scenario, const PreparedSimulation& prepared,
                           const SimulationOptions& options);

/// From a certificate of `scenario`: prepare_simulation(scenario, certificate, options), then run.
SimulationSummary simulate(const Scenario& scenario, const NetworkCertificate& certificate,
                           const SimulationOptions& options);

/// The whole pipeline, each stage once: prepare_simulation(scenario, options), then run.
/// @throws UsageError for invalid options (dt <= 0, unknown --drones-out id, --verify or
///         expm on a system larger than dense_limit).
/// @throws ScenarioError / DesignError from the design (invalid poles, failed assumptions).
/// @throws NumericalError if the integrator fails on a stable network.
/// @throws std::runtime_error if the CSV cannot be written (no partial file is left).
SimulationSummary simulate(const Scenario& scenario, const SimulationOptions& options);

/// The summary in the `key: value` lines of docs/simulation.md.
void print_summary(std::ostream& out, const SimulationSummary& summary);

}  // namespace formpursuit
