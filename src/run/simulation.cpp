#include "formpursuit/run/simulation.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <iomanip>
#include <ostream>
#include <sstream>
#include <stdexcept>

#include "formpursuit/certify/certification.hpp"
#include "formpursuit/core/errors.hpp"
#include "formpursuit/core/format.hpp"
#include "formpursuit/loop/feedforward.hpp"
#include "formpursuit/loop/loop_factory.hpp"
#include "formpursuit/loop/sampled_data.hpp"
#include "formpursuit/loop/saturation.hpp"
#include "formpursuit/model/ranges.hpp"
#include "formpursuit/numerics/spectral.hpp"

namespace formpursuit {
namespace {

using Eigen::Index;
using Eigen::VectorXd;
using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

/// The linear solver's counters in the statistics line: KLU's refactorisations, or for GMRES
/// the preconditioner's and the Krylov iterations.
std::string linear_solver_counts(const SimulationSummary& s) {
  const auto& st = s.stats;
  const bool gmres = s.integrator.ends_with("-gmres");
  std::string text = gmres ? ", linear setups (preconditioner refactorisations) " : ", linear setups (KLU refactorisations) ";
  text += std::to_string(st.linear_setups);
  if (gmres)
    text += ", gmres iterations " + std::to_string(st.linear_iterations) + ", gmres failures " +
            std::to_string(st.linear_failures);
  return text;
}

std::string vec3(const Eigen::Vector3d& v, int precision = 6) {
  return "(" + format_significant(v.x(), precision) + ", " + format_significant(v.y(), precision) + ", " + format_significant(v.z(), precision) + ")";
}

void validate(const Scenario& scenario, const SimulationOptions& o) {
  // The ranges of the one table the scenario file is read by (model/ranges.hpp): the same
  // value gets the same words here (exit 2, the option) as in the file (exit 3, the JSON path).
  const auto check = [](const RealRange& range, double value) {
    if (const auto why = range_violation(range, value)) throw UsageError(std::string(range.option) + ": " + *why);
  };
  check(ranges::t_end, o.t_end);
  check(ranges::dt, o.dt);
  check(ranges::rtol, o.rtol);
  check(ranges::atol, o.atol);
  if (const auto why = output_grid_violation(o.t_end, o.dt)) throw UsageError("--t-end / --dt: " + *why);
  if (o.u_max) check(ranges::u_max, *o.u_max);
  if (o.drones_out)
    for (int id : *o.drones_out)
      if (scenario.index_of(id) < 0) throw UsageError("--drones-out: no drone with id " + std::to_string(id) + " in the scenario");
}

/// The drones written to the CSV, as indices into Scenario::drones (ascending id).
std::vector<std::size_t> csv_drone_indices(const Scenario& scenario, const SimulationOptions& o) {
  std::vector<std::size_t> out;
  if (!o.drones_out) {
    for (std::size_t i = 0; i < scenario.drones.size(); ++i) out.push_back(i);
    return out;
  }
  for (int id : *o.drones_out) out.push_back(static_cast<std::size_t>(scenario.index_of(id)));
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  return out;
}

/// CVODE's options for a run of `system`: tolerances, and for --linear-solver gmres the
/// preconditioner's blocks (state_groups).
CvodeOptions cvode_options(const ClosedLoopSystem& system, const GraphAnalysis& graph, const SimulationOptions& o,
                           IntegrationMethod m, bool throw_on_failure) {
  CvodeOptions c;
  c.method = m;
  c.rtol = o.rtol;
  c.atol = o.atol;
  c.throw_on_failure = throw_on_failure;
  c.linear_solver = o.linear_solver;
  if (o.linear_solver == LinearSolverKind::gmres) c.groups = state_groups(system.layout(), graph);
  return c;
}

std::unique_ptr<Integrator> make_integrator(const ClosedLoopSystem& system, const GraphAnalysis& graph,
                                            const SimulationOptions& o, IntegrationMethod m, bool throw_on_failure = true) {
  return make_cvode_integrator(system.A(), cvode_options(system, graph, o, m, throw_on_failure));
}

/// On an unstable network a CVODE failure is the divergence showing, not a numerical fault.
std::unique_ptr<Integrator> make_main_integrator(const ClosedLoopSystem& system, const GraphAnalysis& graph,
                                                 const SimulationOptions& o, bool unstable) {
  switch (o.method) {
    case SimulationMethod::expm:
      if (system.dim() > o.dense_limit)
        throw UsageError("--method expm propagates densely; this system has " + std::to_string(system.dim()) +
                         " states (limit " + std::to_string(o.dense_limit) + "): use --method bdf");
      return make_exact_integrator(system.A());
    case SimulationMethod::adams:
      return make_integrator(system, graph, o, IntegrationMethod::adams, !unstable);
    case SimulationMethod::automatic:  // exact and cheaper below the measured crossover (unless gmres was asked for)
      if (system.dim() <= o.auto_expm_states && o.linear_solver == LinearSolverKind::klu)
        return make_exact_integrator(system.A());
      break;
    case SimulationMethod::bdf:
      break;
  }
  return make_integrator(system, graph, o, IntegrationMethod::bdf, !unstable);
}

/// --sample-period's preconditions (model.md section 9 is the robust law in physical coordinates).
/// The dense limit applies to the exact propagator (--method expm) and to --verify's reference
/// only; the CVODE sampled integrator is sparse.
void validate_sampled(const SimulationOptions& o, Index dim) {
  const double T = *o.sample_period;
  if (const auto why = range_violation(ranges::sample_period, T)) throw UsageError("--sample-period: " + *why);
  if (o.t_end / T > kMaxOutputSteps)
    throw UsageError("--sample-period " + format_significant(T) + ": --t-end / T = " + format_significant(o.t_end / T) + " sampling periods; at most " +
                     std::to_string(static_cast<long long>(kMaxOutputSteps)) + " are supported");
  if (o.controller != Controller::robust)
    throw UsageError("--sample-period discretises the robust IMC law; it cannot be combined with --controller feedforward");
  if (o.coords != Coordinates::physical) throw UsageError("--sample-period runs in physical coordinates; use --coords physical");
  if (o.method == SimulationMethod::expm && dim > o.dense_limit)
    throw UsageError("--sample-period --method expm propagates the sampled loop densely; this system has " +
                     std::to_string(dim) + " states (limit " + std::to_string(o.dense_limit) + "): use --method bdf");
  if (o.verify && dim > o.dense_limit)
    throw UsageError("--verify needs the dense exact sampled transition of the " + std::to_string(dim) +
                     "-state system (limit " + std::to_string(o.dense_limit) + ")");
}

/// The sampled loop's integrator: CVODE re-initialised at every sample (auto, bdf, adams) or
/// the dense exact transition (expm).
std::unique_ptr<Integrator> make_sampled_main_integrator(const Scenario& scenario, const NetworkCertificate& cert,
                                                         const ClosedLoopSystem& system, const SimulationOptions& o,
                                                         bool unstable, const std::vector<double>& input_limits) {
  const double T = *o.sample_period;
  // The clipped held input is not linear: only CVODE (re-initialised at every sample) runs it.
  const bool exact = input_limits.empty() &&
                     (o.method == SimulationMethod::expm ||
                      (o.method == SimulationMethod::automatic && system.dim() <= o.auto_sampled_exact_states &&
                       o.linear_solver == LinearSolverKind::klu));
  if (exact)
    return make_sampled_integrator(sampled_transition(scenario, cert.graph, cert.design, system, T), sampled_hold_generator(system), T);
  const IntegrationMethod m = o.method == SimulationMethod::adams ? IntegrationMethod::adams : IntegrationMethod::bdf;
  if (input_limits.empty())
    return make_sampled_cvode_integrator(scenario, cert.design, system, T, cvode_options(system, cert.graph, o, m, !unstable));
  SampledLinearSystem sampled = sampled_system(scenario, cert.design, system, T);
  sampled.saturation = saturation_channels(system, cert.design, input_limits, AntiWindup::none);
  return make_sampled_cvode_integrator(std::move(sampled), cvode_options(system, cert.graph, o, m, !unstable));
}

/// The exact sampled propagation s(k+1) = Ad s(k) at every output time (expm(Ac tau) s(k)
/// between samples), dim x n_times.
Eigen::MatrixXd sampled_reference(const Scenario& scenario, const NetworkCertificate& cert,
                                  const ClosedLoopSystem& system, const std::vector<double>& times, double T) {
  Eigen::MatrixXd ref(system.dim(), static_cast<Index>(times.size()));
  auto exact =
      make_sampled_integrator(sampled_transition(scenario, cert.graph, cert.design, system, T), sampled_hold_generator(system), T);
  exact->integrate(system.initial_state(), times, [&](std::size_t k, double, const Eigen::Ref<const VectorXd>& x) {
    ref.col(static_cast<Index>(k)) = x;
    return true;
  });
  return ref;
}

/// The per-output bookkeeping of the summary (max|e|, settling, peak u).
struct ErrorTracker {
  double e0{0.0}, final_e{0.0}, peak_e{-1.0}, peak_t{0.0}, peak_u{0.0};
  std::optional<std::size_t> last_violation;  ///< last output index with max|e| > 1 % of e0
  std::size_t count{0};

  void add(std::size_t k, double t, const Outputs& out) {
    const double e = out.max_error();
    if (k == 0) e0 = e;
    if (e > peak_e) { peak_e = e; peak_t = t; }
    if (e > 0.01 * e0 || !std::isfinite(e)) last_violation = k;
    final_e = e;
    peak_u = std::max(peak_u, out.max_input());
    count = k + 1;
  }
  std::optional<double> settling(const std::vector<double>& times) const {
    if (!last_violation) return times.front();  // never above 1 % (e0 = 0)
    const std::size_t next = *last_violation + 1;
    if (next >= count) return std::nullopt;
    return times[next];
  }
};

/// The exact reference (physical coordinates) at every output time, dim x n_times.
Eigen::MatrixXd exact_reference(const ClosedLoopSystem& system, const std::vector<double>& times) {
  Eigen::MatrixXd ref(system.physical_layout().dim, static_cast<Index>(times.size()));
  auto exact = make_exact_integrator(system.physical_A());
  exact->integrate(system.initial_physical_state(), times, [&](std::size_t k, double, const Eigen::Ref<const VectorXd>& x) {
    ref.col(static_cast<Index>(k)) = x;
    return true;
  });
  return ref;
}

}  // namespace

std::string_view to_string(SimulationMethod method) { return enum_name(method); }

std::optional<SimulationMethod> parse_simulation_method(std::string_view name) {
  return parse_enum<SimulationMethod>(name);
}

SimulationOptions SimulationOptions::from_settings(const SimulationSettings& s) {
  SimulationOptions o;
  o.t_end = s.t_end;
  o.dt = s.dt;
  o.rtol = s.rtol;
  o.atol = s.atol;
  return o;
}

namespace {

/// The summary's fields known before integrating: the run's size, settings and predictions.
SimulationSummary summary_header(const Scenario& scenario, const NetworkCertificate& cert,
                                 const ClosedLoopSystem& system, const SimulationOptions& o) {
  SimulationSummary s;
  s.scenario = scenario.name;
  s.drones = scenario.drones.size();
  s.seers = cert.graph.seers.size();
  s.state_dim = system.dim();
  s.coords = o.coords;
  s.rtol = o.rtol;
  s.atol = o.atol;
  s.dt = o.dt;
  s.t_end = o.t_end;
  s.controller = o.controller;
  s.network_abscissa =
      o.controller == Controller::feedforward ? feedforward_abscissa(scenario, cert) : cert.network_abscissa;
  s.unstable = !is_hurwitz(s.network_abscissa);
  s.bias_predicted = cert.consensus_bias;
  for (const Drone& d : scenario.drones) s.ids.push_back(d.id);
  s.nominal_failures = cert.nominal_failures();
  s.certified = s.nominal_failures.empty();
  if (std::vector<double> limits = drone_input_limits(scenario, o.u_max); any_input_limit(limits)) {
    s.input_limits = std::move(limits);
    s.anti_windup = o.anti_windup.value_or(scenario.limits.anti_windup);
  }
  return s;
}

/// --verify: the references, computed before the run, and the comparison at every output.
class Verifier {
 public:
  Verifier(const Scenario& scenario, const NetworkCertificate& cert, const ClosedLoopSystem& system,
           const SimulationOptions& o, const std::vector<double>& times, bool unstable)
      : system_(system) {
    if (!o.verify) return;
    if (o.sample_period) {
      reference_ = sampled_reference(scenario, cert, system, times, *o.sample_period);
      return;
    }
    if (system.physical_layout().dim > o.dense_limit)
      throw UsageError("--verify needs the dense exponential of the " + std::to_string(system.physical_layout().dim) +
                       "-state system (limit " + std::to_string(o.dense_limit) + ")");
    reference_ = exact_reference(system, times);
    if (o.coords == Coordinates::error) run_physical(scenario, cert, o, times, unstable);
  }

  /// Output k at time t: the run's state and its outputs against the references.
  void add(std::size_t k, double t, const Eigen::Ref<const VectorXd>& state, const Outputs& out) {
    if (!reference_) return;
    const VectorXd x = system_.to_physical(state, t);
    const auto ref = reference_->col(static_cast<Index>(k));
    diff_max_ = std::max(diff_max_, (x - ref).lpNorm<Eigen::Infinity>());
    ref_max_ = std::max(ref_max_, ref.lpNorm<Eigen::Infinity>());
    const VectorXd e_ref = system_.physical_outputs().e * ref;
    ver_.max_abs_e_vs_exact = std::max(ver_.max_abs_e_vs_exact, (out.e - e_ref).lpNorm<Eigen::Infinity>());
    if (physical_run_ && k < physical_outputs_) {
      const auto xp = physical_run_->col(static_cast<Index>(k));
      phys_diff_max_ = std::max(phys_diff_max_, (x - xp).lpNorm<Eigen::Infinity>());
      phys_ref_max_ = std::max(phys_ref_max_, xp.lpNorm<Eigen::Infinity>());
      const VectorXd e_p = system_.physical_outputs().e * xp;
      e_phys_max_ = std::max(e_phys_max_, (out.e - e_p).lpNorm<Eigen::Infinity>());
    }
  }

  /// The findings; nullopt without --verify.
  std::optional<VerificationResult> result() const {
    if (!reference_) return std::nullopt;
    VerificationResult ver = ver_;
    ver.relative_error = ref_max_ > 0.0 ? diff_max_ / ref_max_ : diff_max_;
    ver.reference_max_norm = ref_max_;
    if (physical_run_) {
      ver.max_abs_e_vs_physical_run = e_phys_max_;
      ver.relative_error_vs_physical_run = phys_ref_max_ > 0.0 ? phys_diff_max_ / phys_ref_max_ : phys_diff_max_;
    }
    return ver;
  }

 private:
  /// --coords error: the same run in physical coordinates, same integrator settings.
  void run_physical(const Scenario& scenario, const NetworkCertificate& cert, const SimulationOptions& o,
                    const std::vector<double>& times, bool unstable) {
    const ClosedLoopSystem physical(scenario, cert.graph, cert.design, Coordinates::physical);
    physical_run_.emplace(physical.dim(), static_cast<Index>(times.size()));
    const IntegrationMethod m = o.method == SimulationMethod::adams ? IntegrationMethod::adams : IntegrationMethod::bdf;
    auto integ = o.method == SimulationMethod::expm ? make_exact_integrator(physical.A())
                                                     : make_integrator(physical, cert.graph, o, m, !unstable);
    physical_outputs_ = integ->integrate(physical.initial_state(), times,
                                         [&](std::size_t k, double, const Eigen::Ref<const VectorXd>& x) {
                                           physical_run_->col(static_cast<Index>(k)) = x;
                                           return true;
                                         }).outputs;
  }

  const ClosedLoopSystem& system_;
  std::optional<Eigen::MatrixXd> reference_;
  std::optional<Eigen::MatrixXd> physical_run_;  // --coords error: the physical run's states
  std::size_t physical_outputs_{0};
  VerificationResult ver_;
  double diff_max_{0.0}, ref_max_{0.0}, phys_diff_max_{0.0}, phys_ref_max_{0.0}, e_phys_max_{0.0};
};

/// The run's integrator. With a sample period the sampled loop's spectral radius decides
/// `unstable` (recorded in s).
std::unique_ptr<Integrator> run_integrator(const Scenario& scenario, const NetworkCertificate& cert,
                                           const ClosedLoopSystem& system, const SimulationOptions& o,
                                           SimulationSummary& s) {
  if (!s.input_limits.empty() && !o.sample_period)  // actuator limits: the piecewise-linear loop
    return make_saturated_cvode_integrator(saturated_system(system, cert.design, s.input_limits, s.anti_windup),
                                           cvode_options(system, cert.graph, o, o.method == SimulationMethod::adams ? IntegrationMethod::adams : IntegrationMethod::bdf, !s.unstable));
  if (!o.sample_period) return make_main_integrator(system, cert.graph, o, s.unstable);
  const SampledStability st = sampled_stability(scenario, cert, *o.sample_period);
  s.sample_period = o.sample_period;
  s.sampled_spectral_radius = st.spectral_radius;
  s.unstable = !st.stable();
  return make_sampled_main_integrator(scenario, cert, system, o, s.unstable, s.input_limits);
}

/// What the integration loop leaves behind besides the summary flags.
struct RunRecord {
  ErrorTracker track;
  std::optional<SaturationTracker> saturation;  ///< with actuator limits
  Outputs last;
  IntegrationResult result;
};

/// Integrates over `times`: every output goes to the tracker, the sink and the verifier; the
/// run stops on cancellation or at the divergence limit (flags in s).
RunRecord integrate_run(const ClosedLoopSystem& system, Integrator& integrator, const std::vector<double>& times,
                        const SimulationOptions& o, OutputSink& sink, Verifier& verifier, SimulationSummary& s) {
  RunRecord rec;
  if (!s.input_limits.empty()) rec.saturation.emplace(s.input_limits);
  const VectorXd xi0 = system.initial_state();
  const double divergence_limit = o.divergence_growth * std::max(1.0, xi0.lpNorm<Eigen::Infinity>());
  rec.result = integrator.integrate(xi0, times, [&](std::size_t k, double t, const Eigen::Ref<const VectorXd>& state) {
    Outputs out = system.outputs(state, t);
    rec.track.add(k, t, out);
    if (rec.saturation) rec.saturation->add(t, out.u);
    s.t_reached = t;
    sink.row(t, out);
    verifier.add(k, t, state, out);
    rec.last = std::move(out);
    if (o.progress) o.progress(t, times.back());
    if (o.cancelled && o.cancelled()) { s.interrupted = true; return false; }
    const double norm = state.lpNorm<Eigen::Infinity>();
    if (!(norm <= divergence_limit)) { s.diverged = true; return false; }
    return true;
  });
  return rec;
}

/// The metrics of a finished run: max|e|, settling, peak u, the consensus bias found.
void record_metrics(const Scenario& scenario, const RunRecord& rec, const std::vector<double>& times,
                    SimulationSummary& s) {
  s.stats = rec.result.stats;
  s.outputs = rec.result.outputs;
  if (!rec.result.failure.empty()) {
    s.diverged = true;
    s.integrator_failure = rec.result.failure;
  }
  s.initial_error = rec.track.e0;
  s.final_error = rec.track.final_e;
  s.peak_error = rec.track.peak_e;
  s.peak_time = rec.track.peak_t;
  s.peak_u = rec.track.peak_u;
  s.settling_time = rec.track.settling(times).value_or(std::numeric_limits<double>::infinity());
  if (rec.saturation) {
    s.saturated_fraction = rec.saturation->fraction();
    s.last_saturation_time = rec.saturation->last_time();
  }
  if (s.diverged || s.interrupted) s.settling_time = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < scenario.drones.size(); ++i) {
    const Index r = static_cast<Index>(3 * i);
    s.bias_found.push_back(rec.last.eta.segment<3>(r) - rec.last.p.segment<3>(r));
    s.bias_deviation = std::max(s.bias_deviation, (s.bias_found.back() - s.bias_predicted).lpNorm<Eigen::Infinity>());
  }
}

/// Actuator limits (model.md section 12) make the loop nonlinear: what cannot run it says so.
void validate_limits(const Scenario& scenario, const SimulationOptions& o) {
  if (!any_input_limit(drone_input_limits(scenario, o.u_max))) return;
  const std::string why = "the actuator limit (limits.u_max / u_max / --u-max) makes the loop nonlinear; ";
  if (o.coords == Coordinates::error)
    throw UsageError(why + "error coordinates need the linear loop: use --coords physical (or --u-max inf)");
  if (o.method == SimulationMethod::expm)
    throw UsageError(why + "the exact propagator (--method expm) needs the linear loop: use --method auto, bdf or adams (or --u-max inf)");
  if (o.linear_solver == LinearSolverKind::gmres)
    throw UsageError(why + "--linear-solver gmres is not supported with it: use --linear-solver klu");
  if (o.verify)
    throw UsageError(why + "--verify compares with the exact linear solution: it cannot be combined with a limit");
  const AntiWindup aw = o.anti_windup.value_or(scenario.limits.anti_windup);
  if (aw != AntiWindup::none && o.controller != Controller::robust)
    throw UsageError("--anti-windup " + std::string(enum_name(aw)) + " acts on the robust law's z_i; it cannot be combined with --controller feedforward");
  if (aw != AntiWindup::none && o.sample_period)
    throw UsageError("--anti-windup " + std::string(enum_name(aw)) + " is implemented for the continuous law only; drop --sample-period or use --anti-windup none");
}

/// The checks of a run's options that need the assembled loop, and the loop itself.
ClosedLoopSystem assemble_run_loop(const Scenario& scenario, const NetworkCertificate& cert,
                                   const SimulationOptions& o) {
  if (o.sample_period && o.coords == Coordinates::error)
    throw UsageError("--sample-period runs in physical coordinates; use --coords physical");
  validate_limits(scenario, o);
  ClosedLoopSystem system = assemble_loop(scenario, cert.graph, cert.design, o.coords, o.controller);
  if (o.sample_period) validate_sampled(o, system.dim());
  return system;
}

}  // namespace

/// What simulate says when it refuses an uncertified design.
constexpr const char* kRefusal = "simulate refuses to run it; --force runs it anyway, labelled UNCERTIFIED";

PreparedSimulation prepare_simulation(const Scenario& scenario, NetworkCertificate certificate,
                                      const SimulationOptions& o) {
  const auto start = Clock::now();
  validate(scenario, o);
  if (!o.force) require_certified(certificate, kRefusal);
  ClosedLoopSystem system = assemble_run_loop(scenario, certificate, o);
  return PreparedSimulation{std::move(certificate), std::move(system), seconds_since(start)};
}

PreparedSimulation prepare_simulation(const Scenario& scenario, const SimulationOptions& o) {
  const auto start = Clock::now();
  validate(scenario, o);
  NetworkCertificate cert = certify_network(scenario, o.threads);
  if (!o.force) require_certified(cert, kRefusal);
  ClosedLoopSystem system = assemble_run_loop(scenario, cert, o);
  return PreparedSimulation{std::move(cert), std::move(system), seconds_since(start)};
}

SimulationSummary simulate(const Scenario& scenario, const PreparedSimulation& prepared, const SimulationOptions& o,
                           OutputSink& sink) {
  const auto start = Clock::now();
  const NetworkCertificate& cert = prepared.certificate;
  const ClosedLoopSystem& system = prepared.system;
  if (system.coordinates() != o.coords || system.controller() != o.controller)
    throw std::invalid_argument("simulate: the prepared loop was assembled for other coordinates or another controller");
  const std::vector<double> times = output_times(o.t_end, o.dt);
  SimulationSummary s = summary_header(scenario, cert, system, o);
  Verifier verifier(scenario, cert, system, o, times, s.unstable);
  sink.begin(scenario, csv_drone_indices(scenario, o));
  std::unique_ptr<Integrator> integrator = run_integrator(scenario, cert, system, o, s);
  s.integrator = integrator->name();
  const auto t_integrate = Clock::now();
  const RunRecord rec = integrate_run(system, *integrator, times, o, sink, verifier, s);
  s.integration_seconds = seconds_since(t_integrate);
  record_metrics(scenario, rec, times, s);
  s.verification = verifier.result();
  sink.end(!s.interrupted);
  s.wall_seconds = prepared.preparation_seconds + seconds_since(start);
  return s;
}

SimulationSummary simulate(const Scenario& scenario, const PreparedSimulation& prepared, const SimulationOptions& o) {
  if (o.csv_path.empty()) {
    MetricsOnlySink sink;
    return simulate(scenario, prepared, o, sink);
  }
  CsvSink sink(o.csv_path);
  SimulationSummary s = simulate(scenario, prepared, o, sink);
  if (sink.committed()) {
    s.csv_path = sink.path();
    s.csv_drones = sink.drones();
  }
  return s;
}

SimulationSummary simulate(const Scenario& scenario, const NetworkCertificate& certificate,
                           const SimulationOptions& options) {
  return simulate(scenario, prepare_simulation(scenario, certificate, options), options);
}

SimulationSummary simulate(const Scenario& scenario, const SimulationOptions& options) {
  return simulate(scenario, prepare_simulation(scenario, options), options);
}

namespace {

/// The integrator statistics line, in the integrator's own terms.
void print_statistics(std::ostream& out, const SimulationSummary& s) {
  const auto& st = s.stats;
  if (s.integrator == "sampled-exact") {
    out << "integrator statistics: sample steps " << st.steps << " (exact one-period transition, one expm";
    if (st.expm_evaluations > 1) out << "; " << st.expm_evaluations - 1 << " more for the rows between samples";
    out << ")\n";
  } else if (s.sample_period) {
    out << "integrator statistics: sample periods " << st.restarts << " (CVODE re-initialised at each), steps " << st.steps
        << ", rhs evals " << st.rhs_evals << linear_solver_counts(s)
        << ", newton iterations " << st.nonlinear_iterations << ", newton failures " << st.nonlinear_failures
        << ", error test failures " << st.error_test_failures << ", last order " << st.last_order << ", last step "
        << format_significant(st.last_step) << " s\n";
  } else if (s.integrator == "expm") {
    out << "integrator statistics: steps " << st.steps << ", expm evaluations " << st.expm_evaluations << "\n";
  } else {
    out << "integrator statistics: steps " << st.steps << ", rhs evals " << st.rhs_evals << linear_solver_counts(s)
        << ", newton iterations " << st.nonlinear_iterations << ", newton failures "
        << st.nonlinear_failures << ", error test failures " << st.error_test_failures << ", last order "
        << st.last_order << ", last step " << format_significant(st.last_step) << " s\n";
  }
}

/// The actuator-limit line (model.md section 12): only with a finite limit.
void print_limits(std::ostream& out, const SimulationSummary& s) {
  const auto [lo, hi] = std::minmax_element(s.input_limits.begin(), s.input_limits.end());
  out << "actuator limit: u_max " << format_significant(*lo);
  if (*hi != *lo) out << " .. " << format_significant(*hi);
  out << " m/s^2 per axis, anti-windup " << enum_name(s.anti_windup) << "; saturated fraction "
      << format_significant(s.saturated_fraction) << " of outputs, last saturated "
      << (s.last_saturation_time ? "at t = " + format_significant(*s.last_saturation_time) + " s" : std::string("never")) << "\n";
}

/// The --verify lines.
void print_verification(std::ostream& out, const SimulationSummary& s) {
  const auto& v = *s.verification;
  if (s.sample_period)
    out << "verify reference: exact sampled propagation s(k+1) = Ad s(k) (dense one-period transition)\n";
  out << "verify relative error vs expm: " << format_significant(v.relative_error, 3) << " (max ||x_ref||_inf " << format_significant(v.reference_max_norm)
      << ")\n";
  out << "verify max |e - e_exact|: " << format_significant(v.max_abs_e_vs_exact, 3) << " m\n";
  if (v.max_abs_e_vs_physical_run)
    out << "verify error vs physical coordinates: max |e_error - e_physical| " << format_significant(*v.max_abs_e_vs_physical_run, 3)
        << " m, relative state difference " << format_significant(*v.relative_error_vs_physical_run, 3) << "\n";
}

}  // namespace

void print_summary(std::ostream& out, const SimulationSummary& s) {
  out << "scenario: " << escape_control(s.scenario) << " (" << s.drones << " drones, " << s.seers << " seeing the target)\n";
  out << "coordinates: " << to_string(s.coords) << " (" << s.state_dim << " states)\n";
  if (s.controller == Controller::feedforward)
    out << "controller: feedforward baseline (model.md section 8; not robust to w_i)\n";
  out << "integrator: " << s.integrator << ", rtol " << format_significant(s.rtol) << ", atol " << format_significant(s.atol) << ", dt " << format_significant(s.dt)
      << " s, t_end " << format_significant(s.t_end) << " s (" << s.outputs << " outputs, last at t = " << format_significant(s.t_reached) << " s)\n";
  out << "max|e| initial: " << format_significant(s.initial_error) << " m\n";
  out << "max|e| peak: " << format_significant(s.peak_error) << " m at t = " << format_significant(s.peak_time) << " s\n";
  out << "max|e| final: " << format_significant(s.final_error) << " m at t = " << format_significant(s.t_reached) << " s\n";
  out << "settling time (1 % of initial max|e|): "
      << (std::isfinite(s.settling_time) ? format_significant(s.settling_time) + " s" : std::string("not settled")) << "\n";
  out << "peak |u|: " << format_significant(s.peak_u) << " m/s^2\n";
  if (!s.input_limits.empty()) print_limits(out, s);
  out << "consensus bias predicted eta_c*: " << vec3(s.bias_predicted, 10) << " m\n";
  if (s.bias_found.size() <= 10)
    for (std::size_t i = 0; i < s.bias_found.size(); ++i)
      out << "consensus bias found, drone " << s.ids[i] << " (eta - p at t = " << format_significant(s.t_reached) << "): "
          << vec3(s.bias_found[i], 10) << " m\n";
  out << "consensus bias max deviation: " << format_significant(s.bias_deviation) << " m\n";
  out << "network abscissa: " << format_significant(s.network_abscissa, 10) << (s.network_abscissa < 0.0 ? " stable" : " unstable")
      << "\n";
  if (s.sample_period)
    out << "sample period: " << format_significant(*s.sample_period) << " s (sampled-data law, model.md section 9), spectral radius "
        << format_significant(*s.sampled_spectral_radius, 10) << (*s.sampled_spectral_radius < 1.0 ? " stable" : " unstable") << "\n";
  if (s.diverged && s.integrator_failure.empty())
    out << "diverged: ||x||_inf grew a million-fold by t = " << format_significant(s.t_reached) << " s; integration stopped there\n";
  if (s.diverged && !s.integrator_failure.empty())
    out << "diverged: the integrator gave up after t = " << format_significant(s.t_reached) << " s on the unstable network ("
        << s.integrator_failure << ")\n";
  if (!s.certified) {
    out << "certificate: UNCERTIFIED (forced): " << s.nominal_failures.size()
        << (s.nominal_failures.size() == 1 ? " nominal check fails" : " nominal checks fail");
    for (std::size_t k = 0; k < std::min<std::size_t>(s.nominal_failures.size(), 3); ++k)
      out << (k ? "; " : ": ") << s.nominal_failures[k];
    if (s.nominal_failures.size() > 3) out << "; and " << s.nominal_failures.size() - 3 << " more";
    out << "\n";
  }
  if (s.interrupted) out << "interrupted at t = " << format_significant(s.t_reached) << " s\n";
  print_statistics(out, s);
  if (s.verification) print_verification(out, s);
  out << "wall time: " << format_significant(s.wall_seconds, 3) << " s (integration " << format_significant(s.integration_seconds, 3) << " s)\n";
  if (!s.csv_path.empty())
    out << "csv: " << s.csv_path << " (" << s.outputs << " rows, " << s.csv_drones << " drones)\n";
}

}  // namespace formpursuit
