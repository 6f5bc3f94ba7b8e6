#include "formpursuit/run/simulation.hpp"

#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <iomanip>
#include <ostream>
#include <sstream>

#include "formpursuit/certify/certification.hpp"
#include "formpursuit/core/errors.hpp"
#include "formpursuit/loop/feedforward.hpp"
#include "formpursuit/loop/sampled_data.hpp"

namespace formpursuit {
namespace {

using Eigen::Index;
using Eigen::VectorXd;
using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

std::string g(double v, int precision = 6) {
  std::ostringstream s;
  s << std::setprecision(precision) << v;
  return s.str();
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
  return "(" + g(v.x(), precision) + ", " + g(v.y(), precision) + ", " + g(v.z(), precision) + ")";
}

void validate(const Scenario& scenario, const SimulationOptions& o) {
  auto positive = [](double v) { return std::isfinite(v) && v > 0.0; };
  if (!(std::isfinite(o.t_end) && o.t_end >= 0.0)) throw UsageError("--t-end must be a finite number >= 0, got " + g(o.t_end));
  if (!positive(o.dt)) throw UsageError("--dt must be a positive number, got " + g(o.dt));
  if (o.t_end / o.dt > kMaxOutputSteps)
    throw UsageError("--t-end / --dt = " + g(o.t_end / o.dt) + " output steps; at most " +
                     std::to_string(static_cast<long long>(kMaxOutputSteps)) + " are supported (raise --dt)");
  if (!positive(o.rtol)) throw UsageError("--rtol must be a positive number, got " + g(o.rtol));
  if (!positive(o.atol)) throw UsageError("--atol must be a positive number, got " + g(o.atol));
  if (o.rtol < 1e-15) throw UsageError("--rtol below 1e-15 asks for more than double precision can give");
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

/// The CSV goes to a temporary file beside the destination and is renamed over it only when
/// complete, so a failed or interrupted run never leaves a half-written file.
class AtomicCsvFile {
 public:
  explicit AtomicCsvFile(std::string path) : path_(std::move(path)) {
    const std::filesystem::path dest(path_);
    const std::string base = dest.filename().string();
    temp_ = (dest.parent_path() / ("." + base + ".tmp-" + std::to_string(::getpid()))).string();
    file_ = std::fopen(temp_.c_str(), "wx");  // exclusive: never clobber another file
    if (!file_) throw std::runtime_error("cannot write " + path_ + ": " + std::strerror(errno));
    buffer_.reserve(1 << 16);
  }
  ~AtomicCsvFile() {
    if (file_) std::fclose(file_);
    if (!committed_) std::remove(temp_.c_str());
  }
  AtomicCsvFile(const AtomicCsvFile&) = delete;
  AtomicCsvFile& operator=(const AtomicCsvFile&) = delete;

  void text(std::string_view s) { buffer_.append(s); flush_if_full(); }
  /// One number, round-trip exact (%.17g), preceded by a comma unless first in its row.
  void number(double v, bool first) {
    char buf[32];
    const int len = std::snprintf(buf, sizeof buf, first ? "%.17g" : ",%.17g", v);
    buffer_.append(buf, static_cast<std::size_t>(len));
  }
  void end_row() { buffer_.push_back('\n'); flush_if_full(); }

  void commit() {
    write_out();
    if (std::fflush(file_) != 0 || std::ferror(file_)) fail();
    if (std::fclose(file_) != 0) { file_ = nullptr; fail(); }
    file_ = nullptr;
    if (std::rename(temp_.c_str(), path_.c_str()) != 0) fail();
    committed_ = true;
  }

 private:
  void flush_if_full() { if (buffer_.size() > (1 << 16) - 4096) write_out(); }
  void write_out() {
    if (!buffer_.empty() && std::fwrite(buffer_.data(), 1, buffer_.size(), file_) != buffer_.size()) fail();
    buffer_.clear();
  }
  [[noreturn]] void fail() { throw std::runtime_error("cannot write " + path_ + ": " + std::strerror(errno)); }

  std::string path_, temp_;
  std::FILE* file_{nullptr};
  std::string buffer_;
  bool committed_{false};
};

void write_csv_row(AtomicCsvFile& csv, double t, const Outputs& out, const std::vector<std::size_t>& indices) {
  csv.number(t, true);
  for (std::size_t i : indices) {
    const Index r = static_cast<Index>(3 * i);
    for (const VectorXd* q : {&out.p, &out.v, &out.u, &out.e, &out.eta, &out.rhat})
      for (Index a = 0; a < 3; ++a) csv.number((*q)(r + a), false);
  }
  for (Index a = 0; a < 3; ++a) csv.number(out.r0(a), false);
  csv.end_row();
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

/// true when v is a positive integer multiple of T (to 1e-9 in the ratio), or zero.
bool multiple_of(double v, double T) {
  const double r = v / T;
  return std::abs(r - std::round(r)) <= 1e-9 * std::max(1.0, r);
}

/// --sample-period's preconditions (model.md section 9 is the robust law in physical coordinates).
/// The dense limit applies to the exact propagator (--method expm) and to --verify's reference
/// only; the CVODE sampled integrator is sparse.
void validate_sampled(const SimulationOptions& o, Index dim) {
  const double T = *o.sample_period;
  if (!(std::isfinite(T) && T > 0.0)) throw UsageError("--sample-period must be a positive number, got " + g(T));
  if (o.t_end / T > kMaxOutputSteps)
    throw UsageError("--sample-period " + g(T) + ": --t-end / T = " + g(o.t_end / T) + " sampling periods; at most " +
                     std::to_string(static_cast<long long>(kMaxOutputSteps)) + " are supported");
  if (o.controller != Controller::robust)
    throw UsageError("--sample-period discretises the robust IMC law; it cannot be combined with --controller feedforward");
  if (o.coords != Coordinates::physical) throw UsageError("--sample-period runs in physical coordinates; use --coords physical");
  if (!multiple_of(o.dt, T) || !multiple_of(o.t_end, T))
    throw UsageError("--sample-period " + g(T) + ": --dt (" + g(o.dt) + ") and --t-end (" + g(o.t_end) +
                     ") must be multiples of it, so that every output is a sampling instant");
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
                                                         bool unstable) {
  const double T = *o.sample_period;
  const bool exact = o.method == SimulationMethod::expm ||
                     (o.method == SimulationMethod::automatic && system.dim() <= o.auto_sampled_exact_states &&
                      o.linear_solver == LinearSolverKind::klu);
  if (exact) return make_sampled_integrator(sampled_transition(scenario, cert.graph, cert.design, system, T), T);
  const IntegrationMethod m = o.method == SimulationMethod::adams ? IntegrationMethod::adams : IntegrationMethod::bdf;
  return make_sampled_cvode_integrator(scenario, cert.design, system, T, cvode_options(system, cert.graph, o, m, !unstable));
}

/// The exact sampled propagation s(k+1) = Ad s(k) at every output time, dim x n_times.
Eigen::MatrixXd sampled_reference(const Scenario& scenario, const NetworkCertificate& cert,
                                  const ClosedLoopSystem& system, const std::vector<double>& times, double T) {
  Eigen::MatrixXd ref(system.dim(), static_cast<Index>(times.size()));
  auto exact = make_sampled_integrator(sampled_transition(scenario, cert.graph, cert.design, system, T), T);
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

std::string_view to_string(SimulationMethod method) {
  switch (method) {
    case SimulationMethod::automatic: return "auto";
    case SimulationMethod::expm: return "expm";
    case SimulationMethod::bdf: return "bdf";
    case SimulationMethod::adams: return "adams";
  }
  return "?";
}

std::optional<SimulationMethod> parse_simulation_method(std::string_view name) {
  for (auto m : {SimulationMethod::automatic, SimulationMethod::expm, SimulationMethod::bdf, SimulationMethod::adams})
    if (name == to_string(m)) return m;
  return std::nullopt;
}

SimulationOptions SimulationOptions::from_settings(const SimulationSettings& s) {
  SimulationOptions o;
  o.t_end = s.t_end;
  o.dt = s.dt;
  o.rtol = s.rtol;
  o.atol = s.atol;
  return o;
}

std::string csv_header(const Scenario& scenario, const std::vector<std::size_t>& indices) {
  std::string h = "t";
  for (std::size_t i : indices) {
    const std::string id = std::to_string(scenario.drones[i].id);
    for (const char* q : {"p", "v", "u", "e", "eta", "rhat"})
      for (const char* axis : {"_x", "_y", "_z"}) h += "," + std::string(q) + id + axis;
  }
  h += ",r0_x,r0_y,r0_z";
  return h;
}

SimulationSummary simulate(const Scenario& scenario, const SimulationOptions& o) {
  const auto start = Clock::now();
  validate(scenario, o);
  const NetworkCertificate cert = certify_network(scenario, o.threads);
  if (o.sample_period && o.coords == Coordinates::error)
    throw UsageError("--sample-period runs in physical coordinates; use --coords physical");
  const ClosedLoopSystem system(scenario, cert.graph, cert.design, o.coords, o.controller);
  if (o.sample_period) validate_sampled(o, system.dim());
  const std::vector<double> times = output_times(o.t_end, o.dt);
  const std::vector<std::size_t> csv_indices = csv_drone_indices(scenario, o);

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
  s.unstable = !(s.network_abscissa < 0.0);
  s.bias_predicted = cert.consensus_bias;
  for (const Drone& d : scenario.drones) s.ids.push_back(d.id);

  // --verify: the references are computed first and compared on the fly.
  std::optional<Eigen::MatrixXd> reference;
  std::optional<Eigen::MatrixXd> physical_run;  // --coords error: the physical run's states
  std::size_t physical_outputs = 0;
  if (o.verify && o.sample_period) {
    reference = sampled_reference(scenario, cert, system, times, *o.sample_period);
  } else if (o.verify) {
    if (system.physical_layout().dim > o.dense_limit)
      throw UsageError("--verify needs the dense exponential of the " + std::to_string(system.physical_layout().dim) +
                       "-state system (limit " + std::to_string(o.dense_limit) + ")");
    reference = exact_reference(system, times);
    if (o.coords == Coordinates::error) {
      const ClosedLoopSystem physical(scenario, cert.graph, cert.design, Coordinates::physical);
      physical_run.emplace(physical.dim(), static_cast<Index>(times.size()));
      const IntegrationMethod m = o.method == SimulationMethod::adams ? IntegrationMethod::adams : IntegrationMethod::bdf;
      auto integ = o.method == SimulationMethod::expm ? make_exact_integrator(physical.A())
                                                       : make_integrator(physical, cert.graph, o, m, !s.unstable);
      physical_outputs = integ->integrate(physical.initial_state(), times,
                                          [&](std::size_t k, double, const Eigen::Ref<const VectorXd>& x) {
                                            physical_run->col(static_cast<Index>(k)) = x;
                                            return true;
                                          }).outputs;
    }
  }

  std::optional<AtomicCsvFile> csv;
  if (!o.csv_path.empty()) {
    csv.emplace(o.csv_path);
    csv->text(csv_header(scenario, csv_indices));
    csv->end_row();
  }

  ErrorTracker track;
  VerificationResult ver;
  double diff_max = 0.0, ref_max = 0.0, phys_diff_max = 0.0, phys_ref_max = 0.0, e_phys_max = 0.0;
  Outputs last;
  std::unique_ptr<Integrator> integrator;
  if (o.sample_period) {
    const SampledStability st = sampled_stability(scenario, cert, *o.sample_period);
    s.sample_period = o.sample_period;
    s.sampled_spectral_radius = st.spectral_radius;
    s.unstable = !st.stable();
    integrator = make_sampled_main_integrator(scenario, cert, system, o, s.unstable);
  } else {
    integrator = make_main_integrator(system, cert.graph, o, s.unstable);
  }
  const VectorXd xi0 = system.initial_state();
  const double divergence_limit = o.divergence_growth * std::max(1.0, xi0.lpNorm<Eigen::Infinity>());
  s.integrator = integrator->name();
  const auto t_integrate = Clock::now();
  const IntegrationResult run = integrator->integrate(
      xi0, times, [&](std::size_t k, double t, const Eigen::Ref<const VectorXd>& state) {
        Outputs out = system.outputs(state, t);
        track.add(k, t, out);
        s.t_reached = t;
        if (csv) write_csv_row(*csv, t, out, csv_indices);
        if (reference) {
          const VectorXd x = system.to_physical(state, t);
          const auto ref = reference->col(static_cast<Index>(k));
          diff_max = std::max(diff_max, (x - ref).lpNorm<Eigen::Infinity>());
          ref_max = std::max(ref_max, ref.lpNorm<Eigen::Infinity>());
          const VectorXd e_ref = system.physical_outputs().e * ref;
          ver.max_abs_e_vs_exact = std::max(ver.max_abs_e_vs_exact, (out.e - e_ref).lpNorm<Eigen::Infinity>());
          if (physical_run && k < physical_outputs) {
            const auto xp = physical_run->col(static_cast<Index>(k));
            phys_diff_max = std::max(phys_diff_max, (x - xp).lpNorm<Eigen::Infinity>());
            phys_ref_max = std::max(phys_ref_max, xp.lpNorm<Eigen::Infinity>());
            const VectorXd e_p = system.physical_outputs().e * xp;
            e_phys_max = std::max(e_phys_max, (out.e - e_p).lpNorm<Eigen::Infinity>());
          }
        }
        last = std::move(out);
        if (o.progress) o.progress(t, times.back());
        if (o.cancelled && o.cancelled()) { s.interrupted = true; return false; }
        const double norm = state.lpNorm<Eigen::Infinity>();
        if (!(norm <= divergence_limit)) { s.diverged = true; return false; }
        return true;
      });
  s.integration_seconds = seconds_since(t_integrate);
  s.stats = run.stats;
  s.outputs = run.outputs;
  if (!run.failure.empty()) {
    s.diverged = true;
    s.integrator_failure = run.failure;
  }

  s.initial_max_error = track.e0;
  s.final_max_error = track.final_e;
  s.peak_max_error = track.peak_e;
  s.peak_time = track.peak_t;
  s.peak_input = track.peak_u;
  s.settling_time = track.settling(times);
  if (s.diverged || s.interrupted) s.settling_time.reset();
  for (std::size_t i = 0; i < scenario.drones.size(); ++i) {
    const Index r = static_cast<Index>(3 * i);
    s.bias_found.push_back(last.eta.segment<3>(r) - last.p.segment<3>(r));
    s.bias_deviation = std::max(s.bias_deviation, (s.bias_found.back() - s.bias_predicted).lpNorm<Eigen::Infinity>());
  }
  if (reference) {
    ver.relative_error = ref_max > 0.0 ? diff_max / ref_max : diff_max;
    ver.reference_max_norm = ref_max;
    if (physical_run) {
      ver.max_abs_e_vs_physical_run = e_phys_max;
      ver.relative_error_vs_physical_run = phys_ref_max > 0.0 ? phys_diff_max / phys_ref_max : phys_diff_max;
    }
    s.verification = ver;
  }
  if (csv && !s.interrupted) {
    csv->commit();
    s.csv_path = o.csv_path;
    s.csv_drones = csv_indices.size();
  }
  s.wall_seconds = seconds_since(start);
  return s;
}

void print_summary(std::ostream& out, const SimulationSummary& s) {
  out << "scenario: " << s.scenario << " (" << s.drones << " drones, " << s.seers << " seeing the target)\n";
  out << "coordinates: " << to_string(s.coords) << " (" << s.state_dim << " states)\n";
  if (s.controller == Controller::feedforward)
    out << "controller: feedforward baseline (model.md section 8; not robust to w_i)\n";
  out << "integrator: " << s.integrator << ", rtol " << g(s.rtol) << ", atol " << g(s.atol) << ", dt " << g(s.dt)
      << " s, t_end " << g(s.t_end) << " s (" << s.outputs << " outputs, last at t = " << g(s.t_reached) << " s)\n";
  out << "max|e| initial: " << g(s.initial_max_error) << " m\n";
  out << "max|e| peak: " << g(s.peak_max_error) << " m at t = " << g(s.peak_time) << " s\n";
  out << "max|e| final: " << g(s.final_max_error) << " m at t = " << g(s.t_reached) << " s\n";
  out << "settling time (1 % of initial max|e|): "
      << (s.settling_time ? g(*s.settling_time) + " s" : std::string("not settled")) << "\n";
  out << "peak |u|: " << g(s.peak_input) << " m/s^2\n";
  out << "consensus bias predicted eta_c*: " << vec3(s.bias_predicted, 10) << " m\n";
  if (s.bias_found.size() <= 10)
    for (std::size_t i = 0; i < s.bias_found.size(); ++i)
      out << "consensus bias found, drone " << s.ids[i] << " (eta - p at t = " << g(s.t_reached) << "): "
          << vec3(s.bias_found[i], 10) << " m\n";
  out << "consensus bias max deviation: " << g(s.bias_deviation) << " m\n";
  out << "network abscissa: " << g(s.network_abscissa, 10) << (s.network_abscissa < 0.0 ? " stable" : " unstable")
      << "\n";
  if (s.sample_period)
    out << "sample period: " << g(*s.sample_period) << " s (sampled-data law, model.md section 9), spectral radius "
        << g(*s.sampled_spectral_radius, 10) << (*s.sampled_spectral_radius < 1.0 ? " stable" : " unstable") << "\n";
  if (s.diverged && s.integrator_failure.empty())
    out << "diverged: ||x||_inf grew a million-fold by t = " << g(s.t_reached) << " s; integration stopped there\n";
  if (s.diverged && !s.integrator_failure.empty())
    out << "diverged: the integrator gave up after t = " << g(s.t_reached) << " s on the unstable network ("
        << s.integrator_failure << ")\n";
  if (s.interrupted) out << "interrupted at t = " << g(s.t_reached) << " s\n";
  const auto& st = s.stats;
  if (s.integrator == "sampled-exact") {
    out << "integrator statistics: sample steps " << st.steps << " (exact one-period transition, one expm)\n";
  } else if (s.sample_period) {
    out << "integrator statistics: sample periods " << st.restarts << " (CVODE re-initialised at each), steps " << st.steps
        << ", rhs evals " << st.rhs_evals << linear_solver_counts(s)
        << ", newton iterations " << st.nonlinear_iterations << ", newton failures " << st.nonlinear_failures
        << ", error test failures " << st.error_test_failures << ", last order " << st.last_order << ", last step "
        << g(st.last_step) << " s\n";
  } else if (s.integrator == "expm") {
    out << "integrator statistics: steps " << st.steps << ", expm evaluations " << st.expm_evaluations << "\n";
  } else {
    out << "integrator statistics: steps " << st.steps << ", rhs evals " << st.rhs_evals << linear_solver_counts(s)
        << ", newton iterations " << st.nonlinear_iterations << ", newton failures "
        << st.nonlinear_failures << ", error test failures " << st.error_test_failures << ", last order "
        << st.last_order << ", last step " << g(st.last_step) << " s\n";
  }
  if (s.verification) {
    const auto& v = *s.verification;
    if (s.sample_period)
      out << "verify reference: exact sampled propagation s(k+1) = Ad s(k) (dense one-period transition)\n";
    out << "verify relative error vs expm: " << g(v.relative_error, 3) << " (max ||x_ref||_inf " << g(v.reference_max_norm)
        << ")\n";
    out << "verify max |e - e_exact|: " << g(v.max_abs_e_vs_exact, 3) << " m\n";
    if (v.max_abs_e_vs_physical_run)
      out << "verify error vs physical coordinates: max |e_error - e_physical| " << g(*v.max_abs_e_vs_physical_run, 3)
          << " m, relative state difference " << g(*v.relative_error_vs_physical_run, 3) << "\n";
  }
  out << "wall time: " << g(s.wall_seconds, 3) << " s (integration " << g(s.integration_seconds, 3) << " s)\n";
  if (!s.csv_path.empty())
    out << "csv: " << s.csv_path << " (" << s.outputs << " rows, " << s.csv_drones << " drones)\n";
}

}  // namespace formpursuit
