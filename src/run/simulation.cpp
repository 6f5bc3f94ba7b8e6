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
#include "formpursuit/loop/sampled_saturation.hpp"
#include "formpursuit/loop/saturation.hpp"
#include "formpursuit/loop/unreliable_links.hpp"
#include "formpursuit/loop/switched_sampled.hpp"
#include "formpursuit/model/lag.hpp"
#include "formpursuit/model/ranges.hpp"
#include "formpursuit/model/switching.hpp"
#include "formpursuit/numerics/spectral.hpp"
#include "formpursuit/ode/structured_propagator.hpp"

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

/// The run's links and noise: the options' (merged over the file's by the command line) or
/// the scenario's blocks.
const std::optional<LinkSettings>& run_links(const Scenario& scenario, const SimulationOptions& o) {
  return o.links ? o.links : scenario.links;
}
const std::optional<NoiseSettings>& run_noise(const Scenario& scenario, const SimulationOptions& o) {
  return o.noise ? o.noise : scenario.noise;
}

/// `links` / `noise` need the sampled law (extensions.md section 3): exit 3 naming the file's
/// block, exit 2 naming the options when they came from the command line; and the exact
/// sampled propagator, the one path that steps the per-sample realisation.
void validate_unreliable(const Scenario& scenario, const SimulationOptions& o) {
  const bool links = run_links(scenario, o).has_value(), noise = run_noise(scenario, o).has_value();
  if (!links && !noise) return;
  if (!o.sample_period) {
    if (links && scenario.links && !o.links)
      throw ScenarioError("links", "unreliable links act on the sampled-data law only: give simulation.sample_period "
                                   "or --sample-period");
    if (noise && scenario.noise && !o.noise)
      throw ScenarioError("noise", "sensor noise acts on the sampled-data law only: give simulation.sample_period "
                                   "or --sample-period");
    throw UsageError(std::string(links ? "--loss / --loss-policy / --delay-samples / --link-seed" : "--noise-p / --noise-v / --noise-seed") +
                     ": unreliable links and sensor noise act on the sampled-data law only; give --sample-period");
  }
  const char* what = links ? "unreliable links" : "sensor noise";
  if (o.method == SimulationMethod::bdf || o.method == SimulationMethod::adams || o.linear_solver == LinearSolverKind::gmres)
    throw UsageError(std::string("--method ") + std::string(enum_name(o.method)) + (o.linear_solver == LinearSolverKind::gmres ? " --linear-solver gmres" : "") +
                     ": " + what + " are propagated sample by sample by the exact sampled transition only "
                     "(--method expm or auto); the CVODE sampled integrator does not support them");
  if (o.verify)
    throw UsageError(std::string("--verify compares with the lossless exact propagation Ad^k x0; it does not combine with ") + what);
  // Link indices with switching are those of the graphs' concatenated edge lists (model.md
  // section 11); the lossy, delayed and noisy sampled law is not built per graph yet.
  if (scenario.switching)
    throw UsageError(std::string(what) + " with a switching topology are not supported yet (the sampled law with "
                     "links and noise runs on one fixed graph); remove the `links` / `noise` block or the `switching` block");
}

/// The scenario a run integrates: the file's with --tau (SimulationOptions::tau) applied.
/// Without --tau it is the file's own, not a copy (a scenario is linear in N: 0.9 kB per
/// generated drone, alive through the integration; docs/performance.md section 15);
/// `lagged` holds the copy with --tau.
/// @throws UsageError for a tau outside ranges::tau.
const Scenario& run_scenario(const Scenario& file_scenario, const SimulationOptions& o, std::optional<Scenario>& lagged) {
  if (!o.tau) return file_scenario;  // with_lag(s, nullopt) == s
  if (const auto why = range_violation(ranges::tau, *o.tau)) throw UsageError("--tau: " + *why);
  lagged = with_lag(file_scenario, o.tau);
  return *lagged;
}

/// The inner-loop lag (model.md section 12) is built for the fixed graph's robust loop: with a
/// switching topology the per-graph loops would drop it, so the combination is refused.
/// @throws UsageError for a lag with `switching`.
void validate_lag_combinations(const Scenario& scenario) {
  if (any_lag(scenario) && scenario.switching)
    throw UsageError("the inner-loop lag (inner_loop.tau / tau / --tau) is not supported with a switching topology "
                     "yet; remove the `switching` block or the lag (--tau 0)");
}

/// Actuator limits (model.md section 12) were built for the fixed graph's loops (continuous,
/// CVODE sampled, and the exact sampled law with links / noise, which clips the held input):
/// with a switching topology the limit would be silently ignored, so the combination is
/// refused (exit 2).
/// @throws UsageError for a finite limit with `switching`.
void validate_limit_combinations(const Scenario& scenario, const SimulationOptions& o) {
  if (!any_input_limit(drone_input_limits(scenario, o.u_max))) return;
  const std::string why = "the actuator limit (limits.u_max / u_max / --u-max) ";
  if (scenario.switching)
    throw UsageError(why + "is not supported with a switching topology yet (the saturated loop runs on one fixed "
                           "graph); remove the `switching` block or the limit (--u-max inf)");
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
  validate_unreliable(scenario, o);
  validate_limit_combinations(scenario, o);
  validate_lag_combinations(scenario);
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
  c.klu_ordering = o.klu_ordering == KluOrdering::amd ? 0 : 1;  // CvodeOptions: 0 AMD, 1 COLAMD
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
      return make_structured_exact_integrator(system.A());
    case SimulationMethod::adams:
      return make_integrator(system, graph, o, IntegrationMethod::adams, !unstable);
    case SimulationMethod::automatic:  // exact and cheaper below the measured crossover (unless gmres was asked for)
      if (system.dim() <= o.auto_expm_states && o.linear_solver == LinearSolverKind::klu)
        return make_structured_exact_integrator(system.A());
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
                                                         bool unstable, const std::vector<double>& input_limits,
                                                         AntiWindup anti_windup) {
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
  sampled.saturation = sampled_saturation_channels(system, cert.design, input_limits, anti_windup, T);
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

/// The exact switched propagation (one expm per distinct (graph, step)) at every output time.
/// With a sample period: the exact sampled propagation with the graph sigma(kT) at sample k.
Eigen::MatrixXd switched_reference(const Scenario& scenario, const NetworkCertificate& cert, const SwitchedLoop& loop,
                                   const ClosedLoopSystem& system, const SimulationOptions& o,
                                   const std::vector<double>& times) {
  Eigen::MatrixXd ref(system.dim(), static_cast<Index>(times.size()));
  const Switching& switching = *scenario.switching;
  auto exact = o.sample_period
                   ? make_switched_sampled_integrator(
                         scenario, cert.design, loop, *o.sample_period,
                         sampled_switched_intervals(switching, times.back(), *o.sample_period), true, CvodeOptions{})
                   : make_switched_exact_integrator(loop.A, switched_intervals(switching, times.back()));
  exact->integrate(system.initial_state(), times, [&](std::size_t k, double, const Eigen::Ref<const VectorXd>& x) {
    ref.col(static_cast<Index>(k)) = x;
    return true;
  });
  return ref;
}

/// A switching scenario's run: the robust law in physical coordinates, continuous.
void validate_switched(const SimulationOptions& o) {
  if (o.coords != Coordinates::physical)
    throw UsageError("--coords error needs one fixed graph (a fixed eta_c*); a switching scenario runs in physical "
                     "coordinates only: use --coords physical");
  if (o.controller != Controller::robust)
    throw UsageError("--controller feedforward is not available with switching topologies; use --controller robust");
}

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
  o.sample_period = s.sample_period;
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
  if (o.sample_period) {
    s.links = run_links(scenario, o);
    s.noise = run_noise(scenario, o);
  }
  s.nominal_failures = cert.nominal_failures();
  s.certified = s.nominal_failures.empty();
  if (std::vector<double> limits = drone_input_limits(scenario, o.u_max); any_input_limit(limits)) {
    s.input_limits = std::move(limits);
    s.anti_windup = o.anti_windup.value_or(scenario.limits.anti_windup);
  }
  if (any_lag(scenario)) s.lags = drone_lags(scenario);
  return s;
}

/// --verify: the references, computed before the run, and the comparison at every output.
class Verifier {
 public:
  Verifier(const Scenario& scenario, const NetworkCertificate& cert, const ClosedLoopSystem& system,
           const SimulationOptions& o, const std::vector<double>& times, bool unstable,
           const SwitchedLoop* switched = nullptr)
      : system_(system) {
    if (!o.verify) return;
    if (switched) {  // the exact product of matrix exponentials over the switching intervals
      if (system.dim() > o.dense_limit)
        throw UsageError("--verify needs the dense exponentials of the " + std::to_string(system.dim()) +
                         "-state system (limit " + std::to_string(o.dense_limit) + ")");
      reference_ = switched_reference(scenario, cert, *switched, system, o, times);
      return;
    }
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
    auto integ = o.method == SimulationMethod::expm ? make_structured_exact_integrator(physical.A())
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
  const SampledStability st = sampled_stability(scenario, cert, system, *o.sample_period);  // the run's loop, not a second one
  s.sample_period = o.sample_period;
  s.sampled_spectral_radius = st.spectral_radius;
  s.unstable = !st.stable();
  if (s.links || s.noise) {
    if (system.dim() > (o.method == SimulationMethod::expm ? o.dense_limit : o.auto_sampled_exact_states))
      throw UsageError(std::string(s.links ? "unreliable links" : "sensor noise") + " are propagated by the dense exact sampled transition; this system has " +
                       std::to_string(system.dim()) + " states (limit " +
                       std::to_string(o.method == SimulationMethod::expm ? o.dense_limit : o.auto_sampled_exact_states) +
                       (o.method == SimulationMethod::expm ? ")" : " for auto; --method expm up to " + std::to_string(o.dense_limit) + ")"));
    // With a limit the held input is clipped sample by sample (loop/sampled_saturation.hpp).
    std::vector<SaturationChannel> clip;
    if (!s.input_limits.empty())
      clip = sampled_saturation_channels(system, cert.design, s.input_limits, s.anti_windup, *o.sample_period);
    return make_unreliable_sampled_integrator(scenario, cert.design, system, *o.sample_period, s.links.value_or(LinkSettings{}),
                                              s.noise.value_or(NoiseSettings{}), std::move(clip));
  }
  return make_sampled_main_integrator(scenario, cert, system, o, s.unstable, s.input_limits, s.anti_windup);
}

/// Switching instants in (0, t_end] (the intervals start at or before t_end).
std::size_t switch_count(const std::vector<SwitchedInterval>& intervals) { return intervals.size() - 1; }

/// The summary's switching facts: the signal, its switches, the periodic certificate (whose
/// verdict replaces the reference graph's abscissa as "unstable") and the predicted bias.
void switched_header(const Scenario& scenario, const SwitchedLoop& loop, const SimulationOptions& o, SimulationSummary& s) {
  s.switching = loop.certificate.signal;
  if (o.sample_period) {  // the sampled law: no closed-form certificate here (section 10 is continuous)
    s.sample_period = o.sample_period;
    s.switches = switch_count(sampled_switched_intervals(*scenario.switching, o.t_end, *o.sample_period));
    s.bias_predicted_known = false;
    return;
  }
  s.switches = switch_count(switched_intervals(*scenario.switching, o.t_end));
  if (loop.certificate.periodic) {
    s.switched_certificate = loop.certificate.periodic;
    s.unstable = !loop.certificate.periodic->converges();
  }
  s.bias_predicted_known = loop.certificate.consensus_bias.has_value();
  if (s.bias_predicted_known) s.bias_predicted = *loop.certificate.consensus_bias;
}

/// A switched run's integrator: the exact propagator (one expm per distinct (graph, step))
/// where `auto` or `expm` would take it for the fixed loop, CVODE re-initialised at every
/// switch otherwise.
std::unique_ptr<Integrator> switched_run_integrator(const Scenario& scenario, const NetworkCertificate& cert,
                                                    const ClosedLoopSystem& system, const SwitchedLoop& loop,
                                                    const SimulationOptions& o, const SimulationSummary& s) {
  if (o.method == SimulationMethod::expm && system.dim() > o.dense_limit)
    throw UsageError("--method expm propagates densely; this system has " + std::to_string(system.dim()) +
                     " states (limit " + std::to_string(o.dense_limit) + "): use --method bdf");
  const bool exact = o.method == SimulationMethod::expm ||
                     (o.method == SimulationMethod::automatic && system.dim() <= o.auto_expm_states &&
                      o.linear_solver == LinearSolverKind::klu);
  const IntegrationMethod m = o.method == SimulationMethod::adams ? IntegrationMethod::adams : IntegrationMethod::bdf;
  if (o.sample_period) {
    const double T = *o.sample_period;
    const bool sampled_exact = o.method == SimulationMethod::expm ||
                               (o.method == SimulationMethod::automatic && system.dim() <= o.auto_sampled_exact_states &&
                                o.linear_solver == LinearSolverKind::klu);
    return make_switched_sampled_integrator(scenario, cert.design, loop, T,
                                            sampled_switched_intervals(*scenario.switching, o.t_end, T), sampled_exact,
                                            cvode_options(system, cert.graph, o, m, !s.unstable));
  }
  return make_switched_loop_integrator(loop, system.layout(), switched_intervals(*scenario.switching, o.t_end), exact,
                                       cvode_options(system, cert.graph, o, m, !s.unstable));
}

/// What the integration loop leaves behind besides the summary flags.
struct RunRecord {
  ErrorTracker track;
  std::optional<SaturationTracker> saturation;  ///< with actuator limits
  RunMetricsAccumulator metrics{0};
  Outputs last;
  IntegrationResult result;
};

/// The outputs the metrics and the verifier read, e and u, into `out` (its other fields are
/// left as they are): the same products as ClosedLoopSystem::outputs, so the same bits.
void metric_outputs(const ClosedLoopSystem& system, const Eigen::Ref<const VectorXd>& state, double t, Outputs& out) {
  const OutputMatrices& m = system.physical_outputs();
  if (system.coordinates() == Coordinates::physical) {
    out.u.noalias() = m.u * state;
    out.e.noalias() = m.e * state;
    return;
  }
  const VectorXd x = system.to_physical(state, t);
  out.u.noalias() = m.u * x;
  const auto& drones = system.layout().drones;
  out.e.resize(static_cast<Index>(3 * drones.size()));
  for (std::size_t i = 0; i < drones.size(); ++i) out.e.segment<3>(static_cast<Index>(3 * i)) = state.segment<3>(drones[i].x);
}

/// Integrates over `times`: every output goes to the tracker, the sink and the verifier; the
/// run stops on cancellation or at the divergence limit (flags in s). A sink that reads no rows
/// (metrics only) gets rows of e and u alone; the full outputs are then computed once, of
/// the last state (the consensus bias of the summary).
RunRecord integrate_run(const ClosedLoopSystem& system, Integrator& integrator, const std::vector<double>& times,
                        const SimulationOptions& o, OutputSink& sink, Verifier& verifier, SimulationSummary& s) {
  RunRecord rec;
  if (!s.input_limits.empty()) rec.saturation.emplace(s.input_limits);
  rec.metrics = RunMetricsAccumulator(times.size());
  const VectorXd xi0 = system.initial_state();
  const double divergence_limit = o.divergence_growth * std::max(1.0, xi0.lpNorm<Eigen::Infinity>());
  const bool rows = sink.wants_rows();
  Outputs light;
  VectorXd last_state;
  rec.result = integrator.integrate(xi0, times, [&](std::size_t k, double t, const Eigen::Ref<const VectorXd>& state) {
    if (!rows) {
      metric_outputs(system, state, t, light);
      last_state = state;
    }
    Outputs out = rows ? system.outputs(state, t) : Outputs{};
    const Outputs& row = rows ? out : light;
    rec.track.add(k, t, row);
    rec.metrics.add(k, row);
    if (rec.saturation) rec.saturation->add(t, row.u);
    s.t_reached = t;
    sink.row(t, row);
    verifier.add(k, t, state, row);
    if (rows) rec.last = std::move(out);
    if (o.progress) o.progress(t, times.back());
    if (o.cancelled && o.cancelled()) { s.interrupted = true; return false; }
    const double norm = state.lpNorm<Eigen::Infinity>();
    if (!(norm <= divergence_limit)) { s.diverged = true; return false; }
    return true;
  });
  if (!rows && rec.result.outputs > 0) rec.last = system.outputs(last_state, s.t_reached);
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
  if (rec.saturation) s.last_saturation_time = rec.saturation->last_time();
  if (s.diverged || s.interrupted) s.settling_time = std::numeric_limits<double>::infinity();
  s.metrics = rec.metrics.finish(!s.diverged && !s.interrupted);
  if (rec.saturation) s.metrics.saturated_fraction = rec.saturation->fraction();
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
  // The sampled law with links / noise is the exact sampled propagator, which clips the held
  // input: --method expm is its method there (auto takes it too).
  const bool exact_sampled = o.sample_period && (run_links(scenario, o) || run_noise(scenario, o));
  if (o.method == SimulationMethod::expm && !exact_sampled)
    throw UsageError(why + "the exact propagator (--method expm) needs the linear loop: use --method auto, bdf or adams (or --u-max inf)");
  if (o.linear_solver == LinearSolverKind::gmres)
    throw UsageError(why + "--linear-solver gmres is not supported with it: use --linear-solver klu");
  if (o.verify)
    throw UsageError(why + "--verify compares with the exact linear solution: it cannot be combined with a limit");
  const AntiWindup aw = o.anti_windup.value_or(scenario.limits.anti_windup);
  if (aw != AntiWindup::none && o.controller != Controller::robust)
    throw UsageError("--anti-windup " + std::string(enum_name(aw)) + " acts on the robust law's z_i; it cannot be combined with --controller feedforward");
}

/// The checks of a run's options that need the assembled loop, and the loop itself, on the
/// certificate's graph and design (shared, not copied) and the run's scenario.
ClosedLoopSystem assemble_run_loop(const std::shared_ptr<const Scenario>& scenario,
                                   const std::shared_ptr<const NetworkCertificate>& cert, const SimulationOptions& o) {
  std::shared_ptr<const GraphAnalysis> graph(cert, &cert->graph);   // aliasing: owned by the certificate
  std::shared_ptr<const NetworkDesign> design(cert, &cert->design);
  if (scenario->switching) {
    ClosedLoopSystem system = assemble_loop(std::make_shared<const Scenario>(reference_scenario(*scenario)),
                                            std::move(graph), std::move(design), o.coords, o.controller);
    if (o.sample_period) validate_sampled(o, system.dim());
    return system;
  }
  if (o.sample_period && o.coords == Coordinates::error)
    throw UsageError("--sample-period runs in physical coordinates; use --coords physical");
  validate_limits(*scenario, o);
  ClosedLoopSystem system = assemble_loop(scenario, std::move(graph), std::move(design), o.coords, o.controller);
  if (o.sample_period) validate_sampled(o, system.dim());
  return system;
}

/// The scenario a run integrates, shared: the lagged copy with --tau; without it the file's
/// own, i.e. `owner` when the caller shares it (no copy) or else one copy of `file_scenario`.
/// @throws UsageError for a tau outside ranges::tau.
std::shared_ptr<const Scenario> shared_run_scenario(const Scenario& file_scenario, std::shared_ptr<const Scenario> owner,
                                                    const SimulationOptions& o) {
  std::optional<Scenario> lagged;
  const Scenario& scenario = run_scenario(file_scenario, o, lagged);
  if (lagged) return std::make_shared<const Scenario>(std::move(*lagged));
  return owner ? std::move(owner) : std::make_shared<const Scenario>(scenario);
}

}  // namespace

/// What simulate says when it refuses an uncertified design.
constexpr const char* kRefusal = "simulate refuses to run it; --force runs it anyway, labelled UNCERTIFIED";

namespace {

/// The loop on the certificate, the switched loops, the preparation's time. The certificate's
/// per-drone matrices are released first, the regulator solutions X_i, Z_i, Xa_i and the
/// eigenvalue lists of Abar_ci(0) and Abar_ci(w_i): a run reads only the scalars computed from
/// them (residuals, solvability, abscissas, placement error: the verdict and the summary), the
/// error coordinates solve the regulator equations themselves (ErrorCoordinateMap), and they
/// are ~2.5 kB per generated drone, alive through the integration otherwise
/// (docs/performance.md section 15).
PreparedSimulation finish_preparation(const std::shared_ptr<const Scenario>& scenario, NetworkCertificate certificate,
                                      const SimulationOptions& o, Clock::time_point start) {
  for (DroneCertificate& d : certificate.drones) {
    Eigen::MatrixXd().swap(d.regulator.X);
    Eigen::MatrixXd().swap(d.regulator.Z);
    Eigen::MatrixXd().swap(d.regulator.Xa);
    std::vector<std::complex<double>>().swap(d.eigenvalues_nominal);
    std::vector<std::complex<double>>().swap(d.eigenvalues);
  }
  auto cert = std::make_shared<const NetworkCertificate>(std::move(certificate));
  ClosedLoopSystem system = assemble_run_loop(scenario, cert, o);
  PreparedSimulation p{std::move(cert), std::move(system), 0.0, nullptr};
  if (scenario->switching)
    p.switched = std::make_shared<const SwitchedLoop>(assemble_switched_loop(*scenario, *p.certificate, p.system));
  p.preparation_seconds = seconds_since(start);
  return p;
}

/// prepare_simulation of the run's (shared) scenario.
PreparedSimulation prepare_run(const std::shared_ptr<const Scenario>& run, const SimulationOptions& o,
                               Clock::time_point start) {
  const Scenario& scenario = *run;
  validate(scenario, o);
  if (scenario.switching) validate_switched(o);
  // With switching the static stages run on the reference graph (model/switching.hpp).
  NetworkCertificate cert = scenario.switching ? certify_network(reference_scenario(scenario), o.threads)
                                               : certify_network(scenario, o.threads);
  if (!o.force) require_certified(cert, kRefusal);
  return finish_preparation(run, std::move(cert), o, start);
}

}  // namespace

PreparedSimulation prepare_simulation(const Scenario& file_scenario, NetworkCertificate certificate,
                                      const SimulationOptions& o) {
  const auto start = Clock::now();
  const std::shared_ptr<const Scenario> run = shared_run_scenario(file_scenario, nullptr, o);  // --tau: every drone's lag
  const Scenario& scenario = *run;
  // The lag changes the per-drone certificate (Abar_ci(w_i, tau_i)), not the graph or the design.
  if (o.tau && drone_lags(scenario) != drone_lags(file_scenario))
    certificate = certify_network(scenario, certificate.graph, certificate.design, o.threads);
  validate(scenario, o);
  if (scenario.switching) validate_switched(o);
  if (!o.force) require_certified(certificate, kRefusal);
  return finish_preparation(run, std::move(certificate), o, start);
}

PreparedSimulation prepare_simulation(const Scenario& file_scenario, const SimulationOptions& o) {
  const auto start = Clock::now();
  return prepare_run(shared_run_scenario(file_scenario, nullptr, o), o, start);  // --tau: every drone's lag
}

PreparedSimulation prepare_simulation(std::shared_ptr<const Scenario> file_scenario, const SimulationOptions& o) {
  const auto start = Clock::now();
  if (!file_scenario) throw std::invalid_argument("prepare_simulation: a null scenario");
  return prepare_run(shared_run_scenario(*file_scenario, file_scenario, o), o, start);  // --tau: every drone's lag
}

SimulationSummary simulate(const Scenario& file_scenario, const PreparedSimulation& prepared, const SimulationOptions& o,
                           OutputSink& sink) {
  const auto start = Clock::now();
  std::optional<Scenario> lagged;
  const Scenario& scenario = run_scenario(file_scenario, o, lagged);  // as prepare_simulation assembled it
  if (!prepared.certificate) throw std::invalid_argument("simulate: the prepared simulation has no certificate");
  const NetworkCertificate& cert = *prepared.certificate;
  const ClosedLoopSystem& system = prepared.system;
  if (system.coordinates() != o.coords || system.controller() != o.controller)
    throw std::invalid_argument("simulate: the prepared loop was assembled for other coordinates or another controller");
  const std::vector<double> times = output_times(o.t_end, o.dt);
  SimulationSummary s = summary_header(scenario, cert, system, o);
  if (prepared.switched) switched_header(scenario, *prepared.switched, o, s);
  Verifier verifier(scenario, cert, system, o, times, s.unstable, prepared.switched.get());
  sink.begin(scenario, csv_drone_indices(scenario, o));
  std::unique_ptr<Integrator> integrator = prepared.switched
                                               ? switched_run_integrator(scenario, cert, system, *prepared.switched, o, s)
                                               : run_integrator(scenario, cert, system, o, s);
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
  if (s.integrator == "switched-expm") {
    out << "integrator statistics: switching intervals " << st.restarts << ", steps " << st.steps
        << ", expm evaluations " << st.expm_evaluations << " (one per distinct (graph, step))\n";
    return;
  }
  if (s.integrator == "switched-sampled-exact") {
    out << "integrator statistics: switching intervals " << st.restarts << ", sample steps " << st.steps
        << " (exact one-period transition per graph)\n";
    return;
  }
  if (s.integrator.starts_with("switched-sampled-")) {
    out << "integrator statistics: CVODE re-initialisations " << st.restarts << " (at every sample and switch), steps "
        << st.steps << ", rhs evals " << st.rhs_evals << linear_solver_counts(s) << ", newton iterations "
        << st.nonlinear_iterations << ", newton failures " << st.nonlinear_failures << ", error test failures "
        << st.error_test_failures << ", last order " << st.last_order << ", last step "
        << format_significant(st.last_step) << " s\n";
    return;
  }
  if (s.integrator.starts_with("switched-")) {
    out << "integrator statistics: switching intervals " << st.restarts << " (CVODE re-initialised at each), steps "
        << st.steps << ", rhs evals " << st.rhs_evals << linear_solver_counts(s) << ", newton iterations "
        << st.nonlinear_iterations << ", newton failures " << st.nonlinear_failures << ", error test failures "
        << st.error_test_failures << ", last order " << st.last_order << ", last step "
        << format_significant(st.last_step) << " s\n";
    return;
  }
  if (s.integrator.starts_with("sampled-exact")) {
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
      << format_significant(s.metrics.saturated_fraction) << " of outputs, last saturated "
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
  if (!s.lags.empty()) {
    const auto [lo, hi] = std::minmax_element(s.lags.begin(), s.lags.end());
    out << "inner-loop lag: tau " << format_significant(*lo);
    if (*hi != *lo) out << " .. " << format_significant(*hi);
    out << " s (model.md section 12; u_i is the commanded input, the drone receives a_i)\n";
  }
  out << "converged (max|e| final <= 1 % of initial): " << (s.metrics.converged ? "yes" : "no") << "\n";
  out << "rms error (max|e| over the last half of the output times): "
      << (std::isfinite(s.metrics.rms_error) ? format_significant(s.metrics.rms_error) + " m" : std::string("inf (the run stopped early)")) << "\n";
  if (s.bias_predicted_known) out << "consensus bias predicted eta_c*: " << vec3(s.bias_predicted, 10) << " m\n";
  else out << "consensus bias predicted eta_c*: none (no closed form for this switching signal)\n";
  if (s.bias_found.size() <= 10)
    for (std::size_t i = 0; i < s.bias_found.size(); ++i)
      out << "consensus bias found, drone " << s.ids[i] << " (eta - p at t = " << format_significant(s.t_reached) << "): "
          << vec3(s.bias_found[i], 10) << " m\n";
  if (s.bias_predicted_known) out << "consensus bias max deviation: " << format_significant(s.bias_deviation) << " m\n";
  out << (s.switching.empty() ? "network abscissa: " : "network abscissa (reference graph): ") << format_significant(s.network_abscissa, 10) << (s.network_abscissa < 0.0 ? " stable" : " unstable")
      << "\n";
  if (!s.switching.empty()) {
    out << "switching: " << s.switching << "; " << s.switches << (s.switches == 1 ? " switch" : " switches")
        << " up to t = " << format_significant(s.t_end) << " s\n";
    if (s.switched_certificate) {
      const PeriodicCertificate& c = *s.switched_certificate;
      out << "switched certificate: rho_eta " << format_significant(c.rho_eta, 10) << ", rho_theta "
          << format_significant(c.rho_theta, 10) << (c.converges() ? " converges" : " does not converge") << "\n";
    }
  }
  if (s.sample_period && !s.sampled_spectral_radius)
    out << "sample period: " << format_significant(*s.sample_period)
        << " s (sampled-data law, model.md section 9; graph sigma(kT) at sample k: no single spectral radius)\n";
  if (s.sample_period && s.sampled_spectral_radius)
    out << "sample period: " << format_significant(*s.sample_period) << " s (sampled-data law, model.md section 9), spectral radius "
        << format_significant(*s.sampled_spectral_radius, 10) << (*s.sampled_spectral_radius < 1.0 ? " stable" : " unstable") << "\n";
  if (s.links)
    out << "links: loss " << format_significant(s.links->loss) << " per link and sample (policy " << enum_name(s.links->policy)
        << "), delay " << s.links->delay_samples << " samples, seed " << s.links->seed << " (model.md section 11)\n";
  if (s.noise)
    out << "noise: sigma_p " << format_significant(s.noise->sigma_p) << " m, sigma_v " << format_significant(s.noise->sigma_v)
        << " m/s, seed " << s.noise->seed << " (model.md section 12)\n";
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
