#include "formpursuit/batch/sweep.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <stdexcept>

#include "formpursuit/core/errors.hpp"
#include "formpursuit/core/limits.hpp"
#include "formpursuit/core/format.hpp"
#include "formpursuit/loop/sampled_data.hpp"
#include "formpursuit/loop/unreliable_links.hpp"
#include "formpursuit/certify/switched.hpp"
#include "formpursuit/model/input_limit.hpp"
#include "formpursuit/model/lag.hpp"
#include "formpursuit/model/ranges.hpp"
#include "formpursuit/model/switch_variants.hpp"
#include "formpursuit/model/switching.hpp"

namespace formpursuit {
namespace {

/// The parameter values of one point.
struct Parameters {
  std::vector<double> w;
  double mu_eta{0.0};
  double mu_theta{0.0};
};

Parameters parameters_at(const SweepParameter& p, const Scenario& scenario, double value) {
  Parameters pt{{}, scenario.gains.mu_eta, scenario.gains.mu_theta};
  for (const auto& d : scenario.drones) pt.w.push_back(d.w);
  switch (p.kind) {
    case SweepParameter::Kind::all_w:
      for (double& w : pt.w) w = value;
      break;
    case SweepParameter::Kind::one_w: pt.w[p.drone] = value; break;
    case SweepParameter::Kind::mu_eta: pt.mu_eta = value; break;
    case SweepParameter::Kind::mu_theta: pt.mu_theta = value; break;
    case SweepParameter::Kind::sample_period:  // the sampled loop: see sampled_point()
    case SweepParameter::Kind::loss:
    case SweepParameter::Kind::delay:
    case SweepParameter::Kind::sigma_p: break;  // the sampled law's settings: see unreliable_point()
    case SweepParameter::Kind::period:
    case SweepParameter::Kind::dwell: break;  // the switching signal: see switching_point()
    case SweepParameter::Kind::tau: break;      // the lag: see lag_point()
    case SweepParameter::Kind::u_max: break;    // the actuator limit: the run only (evaluate)
  }
  return pt;
}

std::string short_number(double v) { return format_significant(v, 10); }

/// true when v is zero or an integer multiple of T (to 1e-9 in the ratio): sweep --simulate
/// still asks it of every T (simulate --sample-period itself takes any dt and t_end).
bool multiple_of(double v, double T) {
  const double r = v / T;
  return std::abs(r - std::round(r)) <= 1e-9 * std::max(1.0, r);
}

/// --param T: every T >= kMinSamplePeriod; with simulate every T must divide dt and t_end.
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

/// --param tau: every value an inner-loop lag (ranges::tau: finite, >= 0).
void validate_lags(const std::vector<double>& values) {
  for (double x : values)
    if (const auto why = range_violation(ranges::tau, x)) throw UsageError("--param tau: " + *why);
}

/// --param u_max: every value an actuator limit (ranges::u_max: > 0, +inf = none), only with
/// simulate (the limit is not in the linear certificate: without a run a point has nothing of
/// its own to report), and no switching block: the saturated loop runs on one fixed graph, and
/// the sweep's static model (prepare_network_model) would run the top-level `edges` instead.
void validate_sweep_limits(const SweepSpec& s, const Scenario& scenario, const std::vector<double>& values) {
  if (!s.simulate)
    throw UsageError("--param u_max: the actuator limit does not enter the linear certificate (every point's abscissae "
                     "would be the base scenario's), so a point without a run has nothing to report; add --simulate");
  require_fixed_graph_for_limits(scenario, "--param u_max");
  for (double x : values)
    if (const auto why = range_violation(ranges::u_max, x)) throw UsageError("--param u_max: " + *why);
}

/// The scenario of value `v` of a switching parameter (period or dwell).
Scenario switching_variant(const SweepParameter& p, const Scenario& scenario, double v) {
  return p.kind == SweepParameter::Kind::period ? with_switch_period(scenario, v) : with_switch_dwell(scenario, v);
}

/// period, dwell: every value makes a valid signal (with_switch_period / with_switch_dwell
/// check the kind of signal and value > 0); dwell only with simulate; with simulate every run
/// within kMaxSwitchingIntervals (segments() throws the UsageError saying so).
void validate_switching(const SweepSpec& s, const SweepParameter& p, const Scenario& scenario, const std::vector<double>& v) {
  if (p.kind == SweepParameter::Kind::dwell && !s.simulate)
    throw UsageError("--param dwell: random switching has no closed-form certificate (model.md section 10), so a point "
                     "without a run has nothing to report; add --simulate (each point simulates its realised schedule)");
  for (double x : v) {
    const Scenario variant = switching_variant(p, scenario, x);
    if (s.simulate) (void)variant.switching->segments(scenario.simulation.t_end);
  }
}

/// Given values, checked: 1 .. kMaxSweepPoints of them, each finite (--values).
std::vector<double> given_values(const SweepSpec& s, const SweepParameter& p, const Scenario& scenario) {
  if (s.values.size() > static_cast<std::size_t>(kMaxSweepPoints))
    throw UsageError("--values: expected 1 .. " + std::to_string(kMaxSweepPoints) + " values, got " +
                     std::to_string(s.values.size()));
  // u_max: +inf (no limit) is a value too; validate_limits checks the actuator limit's range.
  const RealRange& range = p.kind == SweepParameter::Kind::u_max ? ranges::u_max : ranges::sweep_from;
  for (std::size_t k = 0; k < s.values.size(); ++k)
    if (const auto why = range_violation(range, s.values[k]))
      throw UsageError("--values: value " + std::to_string(k + 1) + ": " + *why);
  if (p.kind == SweepParameter::Kind::sample_period) validate_periods(scenario, s.values, s.simulate);
  if (p.kind == SweepParameter::Kind::tau) validate_lags(s.values);
  if (p.kind == SweepParameter::Kind::u_max) validate_sweep_limits(s, scenario, s.values);
  if (p.switching()) validate_switching(s, p, scenario, s.values);
  return s.values;
}

/// A switching scenario's points are designed on its reference graph and run with its signal
/// (as simulate and montecarlo do); the sampled law's radii (T, loss, delay, sigma_p) are of one
/// fixed graph's transition, which a switching loop does not have: refused, not computed on
/// the top-level `edges`.
void validate_switching_scenario(const SweepSpec& s, const SweepParameter& p, const Scenario& scenario) {
  if (scenario.switching && (p.kind == SweepParameter::Kind::sample_period || p.unreliable()))
    throw UsageError("--param " + s.param + ": the sampled-data radii are those of one fixed graph's transition; with a "
                     "switching topology there is no such certificate (model.md section 10): remove the `switching` "
                     "block, or sweep period, dwell, w, mu_eta, mu_theta or tau");
}

/// The swept values, checked: --count equally spaced from --from to --to, both included.
std::vector<double> sweep_values(const SweepSpec& s, const SweepParameter& p, const Scenario& scenario) {
  validate_switching_scenario(s, p, scenario);
  if (!s.values.empty()) return given_values(s, p, scenario);
  // The command line's words (model/ranges.hpp), for library callers too.
  if (const auto why = count_text_violation(ranges::sweep_count, std::to_string(s.count))) throw UsageError("--count: " + *why);
  if (const auto why = range_violation(ranges::sweep_from, s.from)) throw UsageError("--from: " + *why);
  if (const auto why = range_violation(ranges::sweep_to, s.to)) throw UsageError("--to: " + *why);
  std::vector<double> v;
  for (int k = 0; k < s.count; ++k)
    v.push_back(s.count == 1       ? s.from
                : k + 1 == s.count ? s.to
                                   : s.from + (s.to - s.from) * k / (s.count - 1));
  if (p.kind == SweepParameter::Kind::sample_period) validate_periods(scenario, v, s.simulate);
  if (p.kind == SweepParameter::Kind::tau) validate_lags(v);
  if (p.kind == SweepParameter::Kind::u_max) validate_sweep_limits(s, scenario, v);
  if (p.switching()) validate_switching(s, p, scenario, v);
  if (p.unreliable()) {
    if (!scenario.simulation.sample_period)
      throw UsageError("--param " + s.param + ": a setting of the sampled-data law; the scenario needs simulation.sample_period");
    for (double x : v) {
      if (p.kind == SweepParameter::Kind::delay) {
        if (!(x >= 0.0 && x <= static_cast<double>(ranges::delay_samples.hi) && x == std::floor(x)))
          throw UsageError("--param delay: expected whole numbers of samples 0 .. " + std::to_string(ranges::delay_samples.hi) +
                           " at every point, got " + short_number(x) + " (choose --from/--to/--count so)");
        continue;
      }
      const RealRange& range = p.kind == SweepParameter::Kind::loss ? ranges::loss : ranges::sigma_p;
      if (const auto why = range_violation(range, x)) throw UsageError("--param " + s.param + ": " + *why);
    }
  }
  return v;
}

/// --param T: the sampled loop's radii as equivalent continuous abscissae ln(rho) / T, so that
/// stable = (network < 0) = (rho < 1) as for the other parameters (docs/sampled-data.md).
void sampled_point(const SampledStability& st, SweepPoint& p) {
  const double T = st.T;
  NetworkAbscissa a;
  for (double r : st.drone_radius) a.drones.push_back(std::log(r) / T);
  a.theta_error = st.theta_radius > 0.0 ? std::log(st.theta_radius) / T : -INFINITY;
  a.consensus = st.consensus_radius > 0.0 ? std::log(st.consensus_radius) / T : -INFINITY;
  a.network = std::log(st.spectral_radius) / T;
  p.drone_abscissa = a.drones;
  p.network_abscissa = a.network;
  p.stable = a.stable();
  p.radii = SweepRadii{st.spectral_radius, st.consensus_radius, st.theta_radius, st.drone_radius};
}

/// The whole field as a number (inf, -inf and nan included), or nullopt.
std::optional<double> parse_number(std::string_view text) {
  const std::string s(text);
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  if (s.empty() || end != s.c_str() + s.size()) return std::nullopt;
  return v;
}

std::string parse_point_row(const SweepEvaluator& ev, std::uint64_t k, std::string_view line, std::vector<double>& values) {
  const auto fields = csv_fields(line);
  if (fields.size() != ev.columns())
    return "expected " + std::to_string(ev.columns()) + " fields, got " + std::to_string(fields.size());
  // The position's value compared as a number, bit for bit, not as text: a file written before
  // the shortest formatter spells it with %.17g's digits (0.20000000000000001 for 0.2).
  const double expected = ev.value(k);
  const auto value = parse_number(fields[0]);
  if (!value || std::bit_cast<std::uint64_t>(*value) != std::bit_cast<std::uint64_t>(expected))
    return "expected the value " + format_exact(expected) + ", got '" + std::string(fields[0]) + "'";
  const std::size_t stable = ev.model().size() + 2;
  if (fields[stable] != "0" && fields[stable] != "1") return "the stable column must be 0 or 1";
  std::vector<double> numbers;
  for (const auto field : fields) {
    const auto v = parse_number(field);
    if (!v) return "'" + std::string(field) + "' is not a number";
    numbers.push_back(*v);
  }
  values.insert(values.end(), numbers.begin(), numbers.end());
  return {};
}

}  // namespace

SweepParameter SweepParameter::parse(const std::string& name, const Scenario& scenario) {
  if (name == "w") return {Kind::all_w};
  if (name == "mu_eta") return {Kind::mu_eta};
  if (name == "mu_theta") return {Kind::mu_theta};
  if (name == "T") return {Kind::sample_period};
  if (name == "loss") return {Kind::loss};
  if (name == "delay") return {Kind::delay};
  if (name == "sigma_p") return {Kind::sigma_p};
  if (name == "tau") return {Kind::tau};
  if (name == "u_max") return {Kind::u_max};
  if (name == "period") return {Kind::period};
  if (name == "dwell") return {Kind::dwell};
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
    return {Kind::one_w, static_cast<std::size_t>(index)};
  }
  throw UsageError("--param " + name +
                   ": unknown parameter; expected w_<id> (one drone), w (every drone), mu_eta, mu_theta, T, loss, delay, sigma_p, "
                   "period, dwell, tau, u_max");
}

SweepEvaluator::SweepEvaluator(const Scenario& scenario, SweepSpec spec)
    : spec_(std::move(spec)),
      parameter_(SweepParameter::parse(spec_.param, scenario)),
      values_(sweep_values(spec_, parameter_, scenario)),
      // A switching scenario: the static stages on the reference graph, as a switched simulate
      // does (rescaling a period or a dwell leaves the time-averaged graph unchanged), and
      // every run with the scenario's signal (switching_scenario_).
      model_(prepare_network_model(scenario.switching ? reference_scenario(scenario) : scenario)) {
  if (scenario.switching) switching_scenario_ = scenario;
  if (has_radii()) certificate_ = certify_network(scenario);
  if (has_switched()) certificate_ = certify_network(model_.scenario, model_.graph, model_.design, 1);
  require_certified_base(model_, spec_.simulate, spec_.force, "sweep");
}

SweepPoint SweepEvaluator::evaluate(std::uint64_t k, const std::function<bool()>& cancelled) const {
  const Scenario& scenario = model_.scenario;
  SweepPoint p;
  p.value = value(k);
  const Parameters pt = parameters_at(parameter_, scenario, p.value);
  if (parameter_.unreliable()) {
    // The sampled law at the file's T with this point's link loss, delay or noise.
    const double T = *scenario.simulation.sample_period;
    SampledStability st = sampled_stability(scenario, *certificate_, T);
    Scenario variant = scenario;
    LinkSettings links = scenario.links.value_or(LinkSettings{});
    NoiseSettings noise = scenario.noise.value_or(NoiseSettings{});
    switch (parameter_.kind) {
      case SweepParameter::Kind::loss: links.loss = p.value; variant.links = links; break;
      case SweepParameter::Kind::sigma_p: noise.sigma_p = p.value; variant.noise = noise; break;
      default: {  // delay: the exact radius of the lifted delayed loop
        links.delay_samples = static_cast<long>(p.value);
        variant.links = links;
        const ClosedLoopSystem system(scenario, certificate_->graph, certificate_->design, Coordinates::physical);
        st.spectral_radius = delayed_sampled_radius(scenario, certificate_->design, system, T, links.delay_samples);
      }
    }
    sampled_point(st, p);
    if (spec_.simulate) p.simulation = simulation_metrics(variant, model_, cancelled, std::nullopt, spec_.force);
    return p;
  }
  // What a point's run starts from: the scenario as given (with its switching signal).
  const Scenario& run_base = switching_scenario_ ? *switching_scenario_ : scenario;
  if (parameter_.kind == SweepParameter::Kind::tau) {
    // Every drone's lag = the point's tau: Abar_ci(w_i, tau) per drone (certify/robustness.hpp).
    const Scenario variant = with_lag(run_base, p.value);
    std::vector<double> drones;
    for (std::size_t i = 0; i < scenario.drones.size(); ++i)
      drones.push_back(drone_abscissa_evaluator(model_.design.drones[i], scenario.drones[i].k_nominal, p.value)
                           .abscissa(scenario.drones[i].w));
    const NetworkAbscissa a = combine_network_abscissa(std::move(drones), model_theta_error_abscissa(model_, pt.mu_theta),
                                                       model_consensus_abscissa(model_, pt.mu_eta));
    p.drone_abscissa = a.drones;
    p.network_abscissa = a.network;
    p.stable = a.stable();
    if (spec_.simulate) p.simulation = simulation_metrics(variant, model_, cancelled, std::nullopt, spec_.force);
    return p;
  }
  if (parameter_.switching()) {
    // The switching signal at this period or dwell: the per-drone abscissae are graph-free;
    // period adds the exact periodic certificate, dwell keeps the reference graph's network abscissa.
    const Scenario variant = switching_variant(parameter_, *switching_scenario_, p.value);
    const NetworkAbscissa a = network_abscissa(model_, pt.w, pt.mu_eta, pt.mu_theta);
    p.drone_abscissa = a.drones;
    p.network_abscissa = a.network;
    p.stable = a.stable();
    if (has_switched()) {
      const SwitchedCertificate c = certify_switching(variant, certificate_->design.riccati, certificate_->drones);
      const PeriodicCertificate& pc = *c.periodic;
      p.switched = SweepSwitched{pc.rho_eta, pc.rho_theta};
      double network = std::max(pc.rate_eta, pc.rate_theta);
      for (double d : a.drones) network = std::isnan(d) || std::isnan(network) ? NAN : std::max(network, d);
      p.network_abscissa = network;
      p.stable = pc.converges();
    }
    if (spec_.simulate) p.simulation = simulation_metrics(variant, cancelled, std::nullopt, spec_.force);
    return p;
  }
  if (parameter_.kind == SweepParameter::Kind::u_max) {
    // The linear certificate of the base scenario (the limit is not in it); the run clips every
    // drone's input at the point's u_max, as simulate --u-max does (model/input_limit.hpp).
    const NetworkAbscissa a = network_abscissa(model_, pt.w, pt.mu_eta, pt.mu_theta);
    p.drone_abscissa = a.drones;
    p.network_abscissa = a.network;
    p.stable = a.stable();
    p.simulation = simulation_metrics(with_u_max(scenario, p.value), model_, cancelled, std::nullopt, spec_.force);
    return p;
  }
  if (sampled()) {
    sampled_point(sampled_stability(scenario, *certificate_, p.value), p);
  } else {
    const NetworkAbscissa a = network_abscissa(model_, pt.w, pt.mu_eta, pt.mu_theta);
    p.drone_abscissa = a.drones;
    p.network_abscissa = a.network;
    p.stable = a.stable();
  }
  if (spec_.simulate)
    p.simulation = sampled() ? simulation_metrics(scenario, model_, cancelled, p.value, spec_.force)
                             : simulation_metrics(with_parameters(run_base, pt.w, pt.mu_eta, pt.mu_theta), model_, cancelled,
                                                  std::nullopt, spec_.force);
  return p;
}

std::string SweepEvaluator::header() const {
  const Scenario& scenario = model_.scenario;
  std::string h = "value";
  for (const auto& d : scenario.drones) h += ",abscissa_" + std::to_string(d.id);
  h += ",network_abscissa,stable";
  if (spec_.simulate) h += SimulationMetrics::header();
  // The sampled loop's radii come after the contract's columns so that their positions do not move.
  if (has_radii()) {
    h += ",spectral_radius,consensus_radius,theta_radius";
    for (const auto& d : scenario.drones) h += ",radius_" + std::to_string(d.id);
  }
  if (has_switched()) h += ",rho_eta,rho_theta";
  return h + "\n";
}

std::size_t SweepEvaluator::columns() const {
  const std::size_t n = model_.size();
  return 3 + n + (spec_.simulate ? SimulationMetrics::columns() : 0) + (has_radii() ? 3 + n : 0) + (has_switched() ? 2 : 0);
}

std::vector<double> SweepEvaluator::numbers(const SweepPoint& p) const {
  std::vector<double> v{p.value};
  v.insert(v.end(), p.drone_abscissa.begin(), p.drone_abscissa.end());
  v.push_back(p.network_abscissa);
  v.push_back(p.stable ? 1.0 : 0.0);
  if (p.simulation) {
    const std::vector<double> m = p.simulation->values();
    v.insert(v.end(), m.begin(), m.end());
  }
  if (p.radii) {
    v.insert(v.end(), {p.radii->spectral, p.radii->consensus, p.radii->theta});
    v.insert(v.end(), p.radii->drones.begin(), p.radii->drones.end());
  }
  if (p.switched) v.insert(v.end(), {p.switched->rho_eta, p.switched->rho_theta});
  return v;
}

SweepPoint SweepEvaluator::point(std::span<const double> v) const {
  if (v.size() != columns()) throw std::invalid_argument("SweepEvaluator::point: wrong number of values");
  const std::size_t n = model_.size();
  SweepPoint p;
  p.value = v[0];
  p.drone_abscissa.assign(v.begin() + 1, v.begin() + 1 + static_cast<std::ptrdiff_t>(n));
  p.network_abscissa = v[n + 1];
  p.stable = v[n + 2] != 0.0;
  std::size_t at = n + 3;
  if (spec_.simulate) {
    p.simulation = SimulationMetrics::from_values(v.data() + at);
    at += SimulationMetrics::columns();
  }
  if (has_radii())
    p.radii = SweepRadii{v[at], v[at + 1], v[at + 2],
                         std::vector<double>(v.begin() + static_cast<std::ptrdiff_t>(at + 3),
                                             v.begin() + static_cast<std::ptrdiff_t>(at + 3 + n))};
  if (has_switched()) p.switched = SweepSwitched{v[v.size() - 2], v[v.size() - 1]};
  return p;
}

std::string SweepEvaluator::row(const SweepPoint& p) const {
  std::string out;
  for (const double x : numbers(p)) {
    if (!out.empty()) out += ',';
    out += format_exact(x);
  }
  return out + "\n";
}

double SweepEvaluator::largest_stable_period() const {
  if (!certificate_) throw std::logic_error("largest_stable_period: the sweep is not over T");
  return formpursuit::largest_stable_period(model_.scenario, *certificate_);
}

BatchJob sweep_job(const SweepEvaluator& ev) {
  BatchJob job;
  job.items = ev.points();
  job.chunk_size = 1;  // points are few and may be slow (a simulation each): rows keep flowing
  job.header = ev.header();
  job.evaluate = [&ev](std::uint64_t first, std::uint64_t last, const std::function<bool()>& cancelled) {
    Chunk c;
    c.first = first;
    for (std::uint64_t k = first; k < last; ++k) {
      const SweepPoint p = ev.evaluate(k, cancelled);
      if (p.simulation && p.simulation->interrupted) {
        c.complete = false;  // the points before it are kept, this one is not
        break;
      }
      c.text += ev.row(p);
      const std::vector<double> numbers = ev.numbers(p);
      c.values.insert(c.values.end(), numbers.begin(), numbers.end());
      ++c.count;
    }
    return c;
  };
  job.parse_row = [&ev](std::uint64_t k, std::string_view line, std::vector<double>& values) {
    return parse_point_row(ev, k, line, values);
  };
  job.verify_resumed_ends = !ev.spec().simulate;  // a simulated point is too slow to recompute
  job.count_option = "--count";
  job.row_source = "these options";
  return job;
}

SweepRun run_sweep(const SweepEvaluator& ev, const SweepRunOptions& o) {
  BatchOptions b;
  b.threads = o.threads;
  b.out = o.out;
  b.resume = o.resume;
  b.cancelled = o.cancelled;
  b.transport = o.transport;
  b.on_start = o.on_start;
  SweepRun run;
  const std::size_t width = ev.columns();
  run.batch = run_batch(sweep_job(ev), b, [&](const Chunk& c) {
    for (std::uint64_t i = 0; i < c.count; ++i) {
      const SweepPoint p = ev.point(std::span<const double>(c.values).subspan(i * width, width));
      run.stable_points += p.stable;
      if (o.on_point) o.on_point(p);
    }
  });
  run.complete = run.batch.root && run.batch.rows() == ev.points();
  if (run.complete && ev.sampled()) run.largest_stable_period = ev.largest_stable_period();
  return run;
}

}  // namespace formpursuit
