#include "formpursuit/batch/montecarlo.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <numbers>

#include "formpursuit/core/errors.hpp"
#include "formpursuit/core/format.hpp"
#include "formpursuit/core/limits.hpp"
#include "formpursuit/core/rng.hpp"
#include "formpursuit/loop/saturation.hpp"
#include "formpursuit/model/input_limit.hpp"
#include "formpursuit/model/lag.hpp"
#include "formpursuit/model/ranges.hpp"
#include "formpursuit/model/switch_seed.hpp"
#include "formpursuit/model/switching.hpp"

namespace formpursuit {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Strict number parsing: the whole field, finite.
std::optional<double> parse_finite(std::string_view text) {
  if (text.empty()) return std::nullopt;
  const std::string s(text);
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  if (end != s.c_str() + s.size() || !std::isfinite(v)) return std::nullopt;
  return v;
}

bool needs_draw(const Distribution& d) {
  return d.kind == Distribution::Kind::uniform || d.kind == Distribution::Kind::normal;
}

double draw(const Distribution& d, std::uint64_t seed, std::uint64_t k, std::uint64_t stream, double keep) {
  if (!needs_draw(d)) return d.draw(0.5, 0.5, keep);
  return d.draw(counter_uniform(seed, k, stream, 0), counter_uniform(seed, k, stream, 1), keep);
}

}  // namespace

// ---------------------------------------------------------------------------------------
// Distributions and random numbers

Distribution Distribution::parse(std::string_view text, std::string_view option) {
  Distribution d;
  if (text.empty()) return d;
  const auto fail = [&](const std::string& why) -> Distribution {
    throw UsageError(std::string(option) + ": " + why + " in '" + std::string(text) +
                     "'; expected uniform:LO:HI, normal:MEAN:SD or fixed:V");
  };
  const auto parts = split_text(text, ':');
  std::vector<double> values;
  for (std::size_t k = 1; k < parts.size(); ++k) {
    const auto v = parse_finite(parts[k]);
    if (!v) return fail("'" + std::string(parts[k]) + "' is not a finite number");
    values.push_back(*v);
  }
  const std::string_view kind = parts[0];
  const std::size_t expected = kind == "fixed" ? 1 : 2;
  if (kind != "fixed" && kind != "uniform" && kind != "normal") return fail("unknown distribution '" + std::string(kind) + "'");
  if (values.size() != expected)
    return fail(std::string(kind) + " takes " + std::to_string(expected) + (expected == 1 ? " number" : " numbers"));
  d.a = values[0];
  d.b = expected == 2 ? values[1] : 0.0;
  if (kind == "fixed") d.kind = Kind::fixed;
  if (kind == "uniform") {
    d.kind = Kind::uniform;
    if (d.a > d.b) return fail("LO > HI");
    // a + (b - a) u overflows once HI - LO does: such draws would be infinities.
    if (!std::isfinite(d.b - d.a)) return fail("HI - LO overflows (draws would be infinite)");
  }
  if (kind == "normal") {
    d.kind = Kind::normal;
    if (d.b < 0.0) return fail("SD < 0");
    // |z| of our Box-Muller stays below 9 (u1 >= 2^-53): bound every draw a + SD z.
    if (!std::isfinite(std::abs(d.a) + 9.0 * d.b)) return fail("MEAN + 9 SD overflows (draws would be infinite)");
  }
  return d;
}

double Distribution::draw(double u1, double u2, double keep_value) const {
  switch (kind) {
    case Kind::keep: return keep_value;
    case Kind::fixed: return a;
    case Kind::uniform: return a + (b - a) * u1;
    case Kind::normal: return a + b * box_muller(u1, u2);
  }
  return keep_value;
}

std::string Distribution::describe() const {
  switch (kind) {
    case Kind::keep: return "scenario";
    case Kind::fixed: return "fixed:" + format_shortest(a);
    case Kind::uniform: return "uniform:" + format_shortest(a) + ":" + format_shortest(b);
    case Kind::normal: return "normal:" + format_shortest(a) + ":" + format_shortest(b);
  }
  return "scenario";
}

// ---------------------------------------------------------------------------------------
// Samples

// A switching scenario: the static stages (graph facts, design, the abscissae of every row) on
// its reference graph, as a switched simulate computes them (run/simulation.cpp
// prepare_simulation); each sample runs the switched loop of the scenario as given.
MonteCarloEvaluator::MonteCarloEvaluator(const Scenario& scenario, MonteCarloSpec spec)
    : model_(prepare_network_model(reference_scenario(scenario))), spec_(std::move(spec)) {
  if (scenario.switching) switching_scenario_ = scenario;
  require_certified_base(model_, spec_.simulate, spec_.force, "montecarlo");
  const bool loss = spec_.loss.kind != Distribution::Kind::keep;
  if ((loss || spec_.vary_seeds) && !spec_.simulate)
    throw UsageError(std::string(loss ? "--loss-dist" : "--vary-seeds") +
                     " acts on the simulated runs (the abscissae are the lossless loop's): add --simulate");
  if (spec_.u_max.kind != Distribution::Kind::keep) {
    if (!spec_.simulate)
      throw UsageError("--u-max-dist acts on the simulated runs (an actuator limit is not in the linear certificate: the "
                       "abscissae would not depend on it): add --simulate");
    const bool positive = spec_.u_max.kind != Distribution::Kind::normal && spec_.u_max.a > 0.0 &&
                          (spec_.u_max.kind == Distribution::Kind::fixed || spec_.u_max.b > 0.0);
    if (!positive)
      throw UsageError("--u-max-dist: expected fixed:A or uniform:LO:HI with values > 0 (an actuator limit in m/s^2 per "
                       "axis), got " + spec_.u_max.describe());
    require_fixed_graph_for_limits(scenario, "--u-max-dist");
  }
  if (loss) {
    if (!scenario.simulation.sample_period)
      throw UsageError("--loss-dist: link loss acts on the sampled-data law; the scenario needs simulation.sample_period");
    const bool in_unit = spec_.loss.kind != Distribution::Kind::normal && spec_.loss.a >= 0.0 && spec_.loss.a <= 1.0 &&
                         (spec_.loss.kind == Distribution::Kind::fixed || (spec_.loss.b >= 0.0 && spec_.loss.b <= 1.0));
    if (!in_unit)
      throw UsageError("--loss-dist: expected fixed:P or uniform:LO:HI within [0, 1] (a probability), got " + spec_.loss.describe());
  }
  if (spec_.tau.kind != Distribution::Kind::keep) {
    const bool nonnegative = spec_.tau.kind != Distribution::Kind::normal && spec_.tau.a >= 0.0 &&
                             (spec_.tau.kind == Distribution::Kind::fixed || spec_.tau.b >= 0.0);
    if (!nonnegative)
      throw UsageError("--tau-dist: expected fixed:S or uniform:LO:HI with values >= 0 (an inner-loop lag in s), got " +
                       spec_.tau.describe());
  }
  if (spec_.vary_seeds && !loss && !scenario.links && !scenario.noise && !random_switching())
    throw UsageError("--vary-seeds: the scenario has no links or noise block, no random switching (and no --loss-dist): "
                     "no seed to vary");
  if (!needs_draw(spec_.w) && spec_.tau.kind == Distribution::Kind::keep)
    for (std::size_t i = 0; i < model_.size(); ++i)
      fixed_drone_abscissa_.push_back(model_.drones[i].abscissa(spec_.w.draw(0.5, 0.5, scenario.drones[i].w)));
  if (!needs_draw(spec_.mu_theta))
    fixed_theta_error_ = model_theta_error_abscissa(model_, spec_.mu_theta.draw(0.5, 0.5, scenario.gains.mu_theta));
}

bool MonteCarloEvaluator::random_switching() const {
  return switching_scenario_ && switching_scenario_->switching->is_random();
}

SampleParameters MonteCarloEvaluator::parameters(std::uint64_t k) const {
  const Scenario& s = model_.scenario;
  SampleParameters p;
  p.w.resize(s.drones.size());
  for (std::size_t i = 0; i < p.w.size(); ++i) p.w[i] = draw(spec_.w, spec_.seed, k, kFirstWStream + i, s.drones[i].w);
  p.mu_eta = draw(spec_.mu_eta, spec_.seed, k, kMuEtaStream, s.gains.mu_eta);
  p.mu_theta = draw(spec_.mu_theta, spec_.seed, k, kMuThetaStream, s.gains.mu_theta);
  const std::size_t N = s.drones.size();
  if (spec_.loss.kind != Distribution::Kind::keep)
    p.loss = draw(spec_.loss, spec_.seed, k, loss_stream(N), s.links ? s.links->loss : 0.0);
  if (spec_.vary_seeds) {
    p.link_seed = counter_bits(spec_.seed, k, link_seed_stream(N), 0);
    p.noise_seed = counter_bits(spec_.seed, k, noise_seed_stream(N), 0);
  }
  if (spec_.tau.kind != Distribution::Kind::keep) p.tau = draw(spec_.tau, spec_.seed, k, tau_stream(N), s.inner_loop.tau);
  if (spec_.u_max.kind != Distribution::Kind::keep) p.u_max = draw(spec_.u_max, spec_.seed, k, u_max_stream(N), s.limits.u_max);
  if (spec_.vary_seeds && random_switching()) p.switch_seed = counter_bits(spec_.seed, k, switch_seed_stream(N), 0);
  return p;
}

SampleResult MonteCarloEvaluator::evaluate(std::uint64_t k, const std::function<bool()>& cancelled) const {
  SampleResult r;
  r.index = k;
  r.parameters = parameters(k);
  std::vector<double> drones = fixed_drone_abscissa_;
  if (r.parameters.tau) {  // every drone's lag: Abar_ci(w_i, tau) (certify/robustness.hpp)
    drones.clear();
    for (std::size_t i = 0; i < model_.size(); ++i)
      drones.push_back(drone_abscissa_evaluator(model_.design.drones[i], model_.scenario.drones[i].k_nominal, *r.parameters.tau)
                           .abscissa(r.parameters.w[i]));
  } else if (drones.empty()) {
    for (std::size_t i = 0; i < model_.size(); ++i) drones.push_back(model_.drones[i].abscissa(r.parameters.w[i]));
  }
  const double theta =
      needs_draw(spec_.mu_theta) ? model_theta_error_abscissa(model_, r.parameters.mu_theta) : fixed_theta_error_;
  r.abscissa = combine_network_abscissa(std::move(drones), theta, model_consensus_abscissa(model_, r.parameters.mu_eta));
  if (spec_.simulate) {
    // A switching scenario runs as given (its signal), on the reference graph's design.
    Scenario variant = with_parameters(switching_scenario_ ? *switching_scenario_ : model_.scenario, r.parameters.w,
                                       r.parameters.mu_eta, r.parameters.mu_theta);
    const SampleParameters& q = r.parameters;
    if (q.loss || (q.link_seed && variant.links)) {
      LinkSettings links = variant.links.value_or(LinkSettings{});
      if (q.loss) links.loss = *q.loss;
      if (q.link_seed) links.seed = *q.link_seed;
      variant.links = links;
    }
    if (q.noise_seed && variant.noise) variant.noise->seed = *q.noise_seed;
    if (q.tau) variant = with_lag(variant, *q.tau);
    if (q.u_max) variant = with_u_max(variant, *q.u_max);
    if (q.switch_seed) variant = with_switch_seed(variant, *q.switch_seed, "--vary-seeds");
    r.simulation = simulation_metrics(variant, model_, cancelled, std::nullopt, spec_.force);
  }
  return r;
}

std::string MonteCarloEvaluator::header() const {
  std::string h = "sample";
  for (const auto& d : model_.scenario.drones) h += ",w_" + std::to_string(d.id);
  h += ",mu_eta,mu_theta";
  for (const auto& d : model_.scenario.drones) h += ",abscissa_" + std::to_string(d.id);
  h += ",network_abscissa,stable";
  if (spec_.simulate) h += SimulationMetrics::header();
  // After every earlier column, so that their positions do not move.
  if (spec_.loss.kind != Distribution::Kind::keep) h += ",loss";
  if (spec_.vary_seeds) h += ",link_seed,noise_seed";
  if (spec_.tau.kind != Distribution::Kind::keep) h += ",tau";
  if (spec_.u_max.kind != Distribution::Kind::keep) h += ",u_max";
  if (spec_.vary_seeds && random_switching()) h += ",switch_seed";
  return h + "\n";
}

std::size_t MonteCarloEvaluator::columns() const { return 5 + 2 * model_.size() + (spec_.simulate ? SimulationMetrics::columns() : 0) +
                                                    (spec_.loss.kind != Distribution::Kind::keep ? 1 : 0) + (spec_.vary_seeds ? 2 : 0) +
                                                    (spec_.tau.kind != Distribution::Kind::keep ? 1 : 0) +
                                                    (spec_.u_max.kind != Distribution::Kind::keep ? 1 : 0) +
                                                    (spec_.vary_seeds && random_switching() ? 1 : 0); }

std::string MonteCarloEvaluator::row(const SampleResult& r) const {
  std::string out = std::to_string(r.index);
  out.reserve(32 * columns());
  auto add = [&out](double v) {
    out += ',';
    append_exact(out, v);
  };
  for (double w : r.parameters.w) add(w);
  add(r.parameters.mu_eta);
  add(r.parameters.mu_theta);
  for (double a : r.abscissa.drones) add(a);
  add(r.abscissa.network);
  out += r.abscissa.stable() ? ",1" : ",0";
  if (r.simulation) {
    for (double v : r.simulation->values()) add(v);
  }
  if (r.parameters.loss) add(*r.parameters.loss);
  if (r.parameters.link_seed) {  // whole numbers up to 2^64 - 1: exact digits, not format_exact (a double)
    out += ',' + std::to_string(*r.parameters.link_seed);
    out += ',' + std::to_string(*r.parameters.noise_seed);
  }
  if (r.parameters.tau) add(*r.parameters.tau);
  if (r.parameters.u_max) add(*r.parameters.u_max);
  if (r.parameters.switch_seed) out += ',' + std::to_string(*r.parameters.switch_seed);
  out += '\n';
  return out;
}

// ---------------------------------------------------------------------------------------
// Statistics

WilsonInterval wilson_interval(std::uint64_t successes, std::uint64_t n, double z) {
  if (n == 0) return {0.0, 1.0};
  const double nn = static_cast<double>(n), p = static_cast<double>(successes) / nn, z2 = z * z;
  const double denominator = 1.0 + z2 / nn;
  const double centre = (p + z2 / (2.0 * nn)) / denominator;
  const double half = z * std::sqrt(p * (1.0 - p) / nn + z2 / (4.0 * nn * nn)) / denominator;
  return {std::max(0.0, centre - half), std::min(1.0, centre + half)};
}

double quantile(std::span<const double> sorted, double p) { return quantile_from_sorted(sorted, p); }

void SummaryAccumulator::add(const SampleOutcome& o) {
  ++s_.samples;
  s_.stable += o.stable;
  if (std::isnan(o.network_abscissa)) {
    ++s_.nan_samples;
    return;
  }
  margins_.add(-o.network_abscissa);
  if (!s_.worst || o.network_abscissa > s_.worst_abscissa) s_.worst = o.index, s_.worst_abscissa = o.network_abscissa;
}

void SummaryAccumulator::add_run(bool converged, double rms_error) {
  ++s_.runs;
  s_.converged += converged;
  if (std::isnan(rms_error)) return;
  if (std::isinf(rms_error)) {  // a diverged run: counted, kept out of the mean (it would be inf)
    ++s_.rms_infinite;
    return;
  }
  // Welford: the mean and the squared deviations without cancellation.
  ++s_.rms_runs;
  const double mean = s_.rms_runs == 1 ? 0.0 : s_.rms_mean;
  const double delta = rms_error - mean;
  s_.rms_mean = mean + delta / static_cast<double>(s_.rms_runs);
  rms_m2_ += delta * (rms_error - s_.rms_mean);
}

MonteCarloSummary SummaryAccumulator::finish() {
  MonteCarloSummary s = s_;
  s.p_stable = s.samples ? static_cast<double>(s.stable) / static_cast<double>(s.samples) : kNaN;
  s.interval = wilson_interval(s.stable, s.samples);
  s.p_converged = s.runs ? static_cast<double>(s.converged) / static_cast<double>(s.runs) : kNaN;
  s.converged_interval = wilson_interval(s.converged, s.runs);
  if (s.rms_runs >= 2) {
    const auto n = static_cast<double>(s.rms_runs);
    s.rms_sd = std::sqrt(rms_m2_ / (n - 1.0));
    const double half = 1.959963984540054 * s.rms_sd / std::sqrt(n);
    s.rms_ci_lo = s.rms_mean - half;
    s.rms_ci_hi = s.rms_mean + half;
  }
  const double ps[3] = {0.05, 0.50, 0.95};
  const std::vector<double> q = margins_.quantiles(ps);
  s.margin_q05 = q[0];
  s.margin_q50 = q[1];
  s.margin_q95 = q[2];
  return s;
}

std::optional<RmsPerSigma> rms_per_sigma(const MonteCarloSummary& summary, const Scenario& scenario) {
  if (summary.rms_runs == 0 || !scenario.noise || !(scenario.noise->sigma_p > 0.0)) return std::nullopt;
  if (any_input_limit(drone_input_limits(scenario, std::nullopt))) return std::nullopt;
  const double sp = scenario.noise->sigma_p;
  return RmsPerSigma{sp, summary.rms_mean / sp, summary.rms_ci_lo / sp, summary.rms_ci_hi / sp};
}

void check_sample_count(std::uint64_t samples) {
  if (const auto why = count_text_violation(ranges::samples, std::to_string(samples)))
    throw UsageError("--samples: " + *why);  // the command line's words (model/ranges.hpp)
}

MonteCarloSummary summarize(std::span<const SampleOutcome> outcomes) {
  SummaryAccumulator acc;
  for (const auto& o : outcomes) acc.add(o);
  return acc.finish();
}

// ---------------------------------------------------------------------------------------
// The batch

namespace {

/// The numbers a chunk carries per sample: network abscissa, stable, and with simulate
/// converged and rms_error.
std::size_t values_per_sample(const MonteCarloEvaluator& ev) { return ev.spec().simulate ? 4 : 2; }

/// The CSV column of `converged` (simulate): the simulation metrics follow stable, and converged
/// is the first of RunMetrics's after final_error, settling_time, peak_u.
std::size_t converged_column(const MonteCarloEvaluator& ev) { return ev.network_column() + 2 + 3; }
static_assert(kRunMetricNames[0] == "converged");
static_assert(kRunMetricNames[1] == "rms_error");  // the column after converged

Chunk evaluate_samples(const MonteCarloEvaluator& ev, std::uint64_t first, std::uint64_t last,
                       const std::function<bool()>& cancelled) {
  Chunk c;
  c.first = first;
  for (std::uint64_t k = first; k < last; ++k) {
    const SampleResult r = ev.evaluate(k, cancelled);
    if (r.simulation && r.simulation->interrupted) {
      c.complete = false;  // the rows before it are kept, this one and later are not
      break;
    }
    c.text += ev.row(r);
    c.values.push_back(r.abscissa.network);
    c.values.push_back(r.abscissa.stable() ? 1.0 : 0.0);
    if (r.simulation) {
      c.values.push_back(!r.simulation->rejected && r.simulation->run.converged ? 1.0 : 0.0);
      c.values.push_back(r.simulation->rejected ? std::numeric_limits<double>::quiet_NaN() : r.simulation->run.rms_error);
    }
    ++c.count;
  }
  return c;
}

std::string parse_sample_row(const MonteCarloEvaluator& ev, std::uint64_t k, std::string_view line,
                             std::vector<double>& values) {
  std::string why = check_sample_row(ev.columns(), ev.network_column(), k, line, values);
  if (!why.empty() || !ev.spec().simulate) return why;
  const std::string_view converged = csv_fields(line)[converged_column(ev)];
  if (converged != "0" && converged != "1" && converged != "nan") {
    values.resize(values.size() - 2);
    return "the converged column must be 0, 1 or nan";
  }
  values.push_back(converged == "1" ? 1.0 : 0.0);  // nan: the design check rejected the sample
  const std::string_view rms_field = csv_fields(line)[converged_column(ev) + 1];
  const auto rms = rms_field == "nan" ? std::optional<double>(std::numeric_limits<double>::quiet_NaN())
                                      : parse_decimal(rms_field, true);
  if (!rms) {
    values.resize(values.size() - 3);
    return "the rms_error column is not a number";
  }
  values.push_back(*rms);
  return {};
}

}  // namespace

BatchJob montecarlo_job(const MonteCarloEvaluator& ev, std::uint64_t samples) {
  BatchJob job;
  job.items = samples;
  job.chunk_size = ev.spec().simulate ? 1 : 256;
  job.header = ev.header();
  job.evaluate = [&ev](std::uint64_t first, std::uint64_t last, const std::function<bool()>& cancelled) {
    return evaluate_samples(ev, first, last, cancelled);
  };
  job.parse_row = [&ev](std::uint64_t k, std::string_view line, std::vector<double>& values) {
    return parse_sample_row(ev, k, line, values);
  };
  job.verify_resumed_ends = !ev.spec().simulate;  // simulated rows are too slow to recompute
  job.count_option = "--samples";
  job.row_source = "this seed and these distributions";
  return job;
}

MonteCarloRun run_montecarlo(const MonteCarloEvaluator& ev, const MonteCarloRunOptions& o) {
  check_sample_count(o.samples);
  SummaryAccumulator summary;
  BatchOptions b;
  b.threads = o.threads;
  b.out = o.out;
  b.resume = o.resume;
  b.cancelled = o.cancelled;
  b.progress = o.progress;
  b.transport = o.transport;
  MonteCarloRun run;
  const std::size_t per = values_per_sample(ev);
  run.batch = run_batch(montecarlo_job(ev, o.samples), b, [&summary, &o, per](const Chunk& c) {
    if (o.on_chunk) o.on_chunk(c);
    for (std::uint64_t i = 0; i < c.count; ++i) {
      summary.add({c.first + i, c.values[per * i], c.values[per * i + 1] != 0.0});
      if (per == 4) summary.add_run(c.values[per * i + 2] != 0.0, c.values[per * i + 3]);
    }
  });
  run.complete = run.batch.root && run.batch.rows() == o.samples;
  if (run.complete) run.summary = summary.finish();
  return run;
}

}  // namespace formpursuit
