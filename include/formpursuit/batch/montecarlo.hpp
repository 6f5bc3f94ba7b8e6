#pragma once
/// @file
/// Monte Carlo over the uncertain parameters (w_i, mu_eta, mu_theta): distributions,
/// counter-based random numbers (row k depends only on (seed, k)), the sample evaluation,
/// the CSV rows, the batch run (threads, ranks, resume: batch_run.hpp) and the summary
/// (P(stable) with its Wilson interval, margin quantiles, the worst sample).

#include <cstdint>
#include <functional>
#include <limits>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "formpursuit/batch/batch_run.hpp"
#include "formpursuit/batch/simulation_metrics.hpp"
#include "formpursuit/core/rng.hpp"
#include "formpursuit/certify/robustness.hpp"
#include "formpursuit/numerics/order_statistics.hpp"

namespace formpursuit {

/// A DIST of the contract: `uniform:LO:HI`, `normal:MEAN:SD`, `fixed:V`, or keep (option omitted:
/// the scenario's value).
struct Distribution {
  enum class Kind { keep, fixed, uniform, normal };
  Kind kind{Kind::keep};
  double a{0.0};  ///< fixed: V; uniform: LO; normal: MEAN
  double b{0.0};  ///< uniform: HI; normal: SD

  /// Parses `text` (an empty text is keep).
  /// @throws UsageError naming `option` and the accepted forms: unknown kind, wrong number of
  ///         fields, a field that is not a finite number, LO > HI, SD < 0.
  static Distribution parse(std::string_view text, std::string_view option);
  /// A value from two independent uniforms in (0, 1): fixed V; uniform LO + (HI - LO) u1;
  /// normal MEAN + SD z with z from Box-Muller; keep returns `keep_value`.
  double draw(double u1, double u2, double keep_value) const;
  /// The text it was parsed from (normalised), "scenario" for keep.
  std::string describe() const;
};

/// Random streams: stream 0 draws mu_eta, 1 mu_theta, 2 + i the w of drone index i; each
/// uses counters 0 and 1 (the two uniforms of a draw).
inline constexpr std::uint64_t kMuEtaStream = 0;
inline constexpr std::uint64_t kMuThetaStream = 1;
inline constexpr std::uint64_t kFirstWStream = 2;
/// With N drones: stream 2 + N draws links.loss (--loss-dist, counters 0 and 1); with
/// --vary-seeds sample k's link seed is counter_bits(seed, k, 3 + N, 0) and its noise seed
/// counter_bits(seed, k, 4 + N, 0) (docs/sampled-data.md section 8).
inline std::uint64_t loss_stream(std::size_t drones) { return kFirstWStream + drones; }
inline std::uint64_t link_seed_stream(std::size_t drones) { return kFirstWStream + drones + 1; }
inline std::uint64_t noise_seed_stream(std::size_t drones) { return kFirstWStream + drones + 2; }
/// With N drones: stream 5 + N draws every drone's inner-loop lag tau (--tau-dist, counters 0
/// and 1; model.md section 12).
inline std::uint64_t tau_stream(std::size_t drones) { return kFirstWStream + drones + 3; }
/// With N drones: stream 6 + N draws every drone's actuator limit u_max (--u-max-dist, counters
/// 0 and 1; model.md section 12); with --vary-seeds on a scenario with random switching, sample
/// k's switching seed (switching.random.seed) is counter_bits(seed, k, 7 + N, 0).
inline std::uint64_t u_max_stream(std::size_t drones) { return kFirstWStream + drones + 4; }
inline std::uint64_t switch_seed_stream(std::size_t drones) { return kFirstWStream + drones + 5; }

struct MonteCarloSpec {
  std::uint64_t seed{1};
  Distribution w;         ///< each drone's w_i, drawn independently (absolute value)
  Distribution mu_eta;
  Distribution mu_theta;
  bool simulate{false};   ///< also simulate each sample (final_error, settling_time, peak_u)
  /// With simulate: run a base design that is not certified, and simulate samples whose
  /// design is not certified (require_certified_base, simulation_metrics).
  bool force{false};
  /// links.loss per sample (`--loss-dist`; fixed or uniform within [0, 1]); needs simulate and
  /// the scenario's simulation.sample_period. Keep: the scenario's links as they are.
  Distribution loss;
  /// `--vary-seeds`: sample k runs with link, noise and (random switching) switching seeds
  /// derived from (seed, k); needs simulate and a `links` or `noise` block (or --loss-dist) or
  /// random switching.
  bool vary_seeds{false};
  /// Every drone's inner-loop lag tau per sample (`--tau-dist`; fixed or uniform with
  /// values >= 0, s): the drones' abscissae are those of Abar_ci(w_i, tau) and, with
  /// simulate, the lagged loop runs. Keep: the scenario's lags as they are.
  Distribution tau;
  /// Every drone's actuator limit per sample (`--u-max-dist`; fixed or uniform with values
  /// > 0, m/s^2 per axis; model/input_limit.hpp): the run clips at it as simulate --u-max does;
  /// the abscissae (the linear certificate) do not depend on it, so it needs simulate. Keep:
  /// the scenario's limits as they are.
  Distribution u_max;
};

struct SampleParameters {
  std::vector<double> w;  ///< like Scenario::drones
  double mu_eta{0.0};
  double mu_theta{0.0};
  std::optional<double> loss;                ///< --loss-dist
  std::optional<std::uint64_t> link_seed;    ///< --vary-seeds
  std::optional<std::uint64_t> noise_seed;   ///< --vary-seeds
  std::optional<double> tau;                 ///< --tau-dist
  std::optional<double> u_max;               ///< --u-max-dist
  std::optional<std::uint64_t> switch_seed;  ///< --vary-seeds with random switching
};

struct SampleResult {
  std::uint64_t index{0};
  SampleParameters parameters;
  NetworkAbscissa abscissa;
  std::optional<SimulationMetrics> simulation;
};

/// Evaluates samples: draws (seed, k) -> parameters -> network abscissa (+ simulation), and
/// formats the CSV. What a distribution keeps fixed is computed once. Immutable after
/// construction: one instance serves every thread.
class MonteCarloEvaluator {
 public:
  /// A switching scenario is designed and certified on its reference graph (model/switching.hpp
  /// reference_scenario), as simulate does, and each sample runs the switched loop.
  /// @throws ScenarioError / DesignError from prepare_network_model; UsageError for force
  ///         without simulate, for --loss-dist, --vary-seeds or --u-max-dist without simulate,
  ///         a distribution outside its values' range, --vary-seeds with no seed to vary;
  ///         with simulate and without force, DesignError if the base design is not certified
  ///         (require_certified_base).
  MonteCarloEvaluator(const Scenario& scenario, MonteCarloSpec spec);

  SampleParameters parameters(std::uint64_t k) const;
  /// Sample k. `cancelled` is handed to the simulation (an interrupted simulation marks the
  /// result's metrics `interrupted`).
  SampleResult evaluate(std::uint64_t k, const std::function<bool()>& cancelled = {}) const;
  /// `sample,w_<id>...,mu_eta,mu_theta,abscissa_<id>...,network_abscissa,stable` (+
  /// `final_error,settling_time,peak_u,converged,rms_error,saturated_fraction` with simulate, +
  /// `loss` with --loss-dist, `link_seed,noise_seed` with --vary-seeds, `tau` with --tau-dist,
  /// `u_max` with --u-max-dist, `switch_seed` with --vary-seeds on random switching), with the
  /// newline.
  std::string header() const;
  std::size_t columns() const;
  /// One CSV row with the newline; numbers round-trip exact (format_exact), stable 1 or 0.
  std::string row(const SampleResult& result) const;
  /// Index of the network_abscissa and stable columns.
  std::size_t network_column() const { return 3 + 2 * model_.size(); }
  const NetworkModel& model() const { return model_; }
  const MonteCarloSpec& spec() const { return spec_; }
  /// The scenario switches topologies at random (switching.random): --vary-seeds then also
  /// derives each sample's switching seed.
  bool random_switching() const;

 private:
  NetworkModel model_;  ///< of the reference graph for a switching scenario
  MonteCarloSpec spec_;
  std::optional<Scenario> switching_scenario_;  ///< a switching scenario as given: what a sample runs
  std::vector<double> fixed_drone_abscissa_;  ///< when w is not drawn
  double fixed_theta_error_{0.0};             ///< when mu_theta is not drawn
};

/// 95 % (by default) Wilson score interval for a binomial proportion successes / n.
struct WilsonInterval {
  double lo{0.0};
  double hi{1.0};
};
/// p = s/n, z the normal quantile: centre (p + z^2/(2n)) / (1 + z^2/n), half-width
/// z sqrt(p(1-p)/n + z^2/(4 n^2)) / (1 + z^2/n); [0, 1] for n = 0.
WilsonInterval wilson_interval(std::uint64_t successes, std::uint64_t n, double z = 1.959963984540054);

/// Quantile of sorted values by linear interpolation between order statistics (position
/// p (n - 1), "type 7"); nan for no values (quantile_from_sorted, numerics/order_statistics.hpp).
double quantile(std::span<const double> sorted, double p);

/// What one finished sample contributes to the summary.
struct SampleOutcome {
  std::uint64_t index{0};
  double network_abscissa{0.0};
  bool stable{false};
};

struct MonteCarloSummary {
  std::uint64_t samples{0};
  std::uint64_t stable{0};
  double p_stable{0.0};
  WilsonInterval interval;
  /// Quantiles of the network margin -network_abscissa (nan rows left out).
  double margin_q05{0.0}, margin_q50{0.0}, margin_q95{0.0};
  std::uint64_t nan_samples{0};
  std::optional<std::uint64_t> worst;  ///< index of the largest network abscissa
  double worst_abscissa{0.0};
  /// With --simulate (run metrics, extensions.md section 4): the simulated samples, those with
  /// converged = 1 (model.md section 11: max|e|(t_end) <= 1 % of max|e|(0); a sample the design
  /// check rejected, converged nan, counts as not converged), p_converged = converged / runs and
  /// its 95 % Wilson interval. runs = 0 without --simulate (p_converged nan, interval [0, 1]).
  std::uint64_t runs{0};
  std::uint64_t converged{0};
  double p_converged{std::numeric_limits<double>::quiet_NaN()};
  WilsonInterval converged_interval;
  /// With --simulate, the runs' finite rms_error (extensions.md section 4; nan runs, rejected
  /// by the design check, left out; rms_infinite runs diverged, rms_error inf, counted apart):
  /// rms_runs of them, their mean m and sample standard deviation s (Welford's update in index
  /// order, so the same bits for any thread count), and the 95 % confidence interval of the
  /// mean m -+ 1.96 s / sqrt(rms_runs) (the central limit theorem; nan below 2 runs). Over
  /// noise seeds (--vary-seeds) this is the noise-driven RMS error of model.md section 12.
  std::uint64_t rms_runs{0};
  std::uint64_t rms_infinite{0};
  double rms_mean{std::numeric_limits<double>::quiet_NaN()};
  double rms_sd{std::numeric_limits<double>::quiet_NaN()};
  double rms_ci_lo{std::numeric_limits<double>::quiet_NaN()}, rms_ci_hi{std::numeric_limits<double>::quiet_NaN()};
};

/// The error per unit noise (model.md section 12): without a limit the sampled loop is linear
/// in its noise, so at a fixed ratio sigma_v / sigma_p the noise-driven RMS error is
/// c sigma_p; c = rms_mean / sigma_p, with the interval scaled alike.
struct RmsPerSigma {
  double sigma_p{0.0};
  double per_sigma{0.0}, lo{0.0}, hi{0.0};  ///< m per m of sigma_p
};

/// rms_mean / sigma_p when the summary has rms runs and the scenario's noise has sigma_p > 0
/// and no actuator limit (a clipped loop is not linear in the noise); nullopt otherwise.
std::optional<RmsPerSigma> rms_per_sigma(const MonteCarloSummary& summary, const Scenario& scenario);

/// The summary built sample by sample, in index order: counts and the worst sample as they
/// come, and the margins for exact quantiles in an OrderStatistics (numerics/
/// order_statistics.hpp): in memory up to 65536 samples, beyond that in an unlinked scratch
/// file (8 bytes a sample on disk, at most 800 MB at kMaxSamples) with a few MiB of memory
/// whatever --samples is. The quantiles are the same bits as sorting every margin in memory.
class SummaryAccumulator {
 public:
  /// @throws std::runtime_error if the scratch file cannot be created or written.
  void add(const SampleOutcome& o);
  /// A simulated sample's `converged` and `rms_error` (--simulate), in the same index order
  /// as add(); a nan rms_error (a rejected sample) is not counted in the rms statistics, an
  /// infinite one (a diverged run) only in rms_infinite.
  void add_run(bool converged, double rms_error = std::numeric_limits<double>::quiet_NaN());
  /// The summary of the samples added so far (selects the margins' order statistics).
  /// @throws std::runtime_error if the scratch file cannot be read.
  MonteCarloSummary finish();

 private:
  MonteCarloSummary s_;
  OrderStatistics margins_;
  double rms_m2_{0.0};  ///< Welford's sum of squared deviations of the rms_error values
};

MonteCarloSummary summarize(std::span<const SampleOutcome> outcomes);

/// @throws UsageError "--samples: expected a whole number 1 .. 100000000, got 'N'" outside that range.
void check_sample_count(std::uint64_t samples);

/// The Monte-Carlo batch over samples [0, samples) (engine.hpp, batch_run.hpp): chunks of 256
/// samples (1 with simulate: a simulated sample takes ~0.1 s, so rows keep flowing), the
/// CSV rows as text and per sample the numbers (network abscissa, stable 1 or 0, and with
/// simulate converged 1 or 0) as values; a
/// resumed row must have the columns, the sample number in sequence and a 0/1 stable column,
/// and the first and last resumed rows are recomputed unless simulate.
BatchJob montecarlo_job(const MonteCarloEvaluator& evaluator, std::uint64_t samples);

struct MonteCarloRunOptions {
  std::uint64_t samples{0};
  unsigned threads{1};  ///< worker threads per rank
  std::string out;      ///< the CSV, appended and flushed as rows finish; empty: none
  bool resume{false};   ///< complete an interrupted `out` instead of starting over
  std::function<bool()> cancelled;  ///< stops the run with a gap-free prefix (not under ranks)
  std::function<void(std::uint64_t done, std::uint64_t todo)> progress;
  ChunkTransport* transport{nullptr};  ///< the ranks of a distributed run; null: one process
  /// Rank 0: every chunk in sample order, as the file receives it (the resumed rows first, as
  /// one chunk without text): where a caller keeps the rows in memory (the Python package).
  std::function<void(const Chunk&)> on_chunk;
};

struct MonteCarloRun {
  BatchResult batch;
  bool complete{false};       ///< rank 0 holds every sample (not interrupted)
  MonteCarloSummary summary;  ///< over every sample, the resumed ones included; when complete
};

/// Runs the Monte Carlo (run_batch of montecarlo_job): the file is the same bytes for any
/// thread count, any rank count and any interruption followed by --resume.
/// @throws as run_batch (UsageError for a file --resume refuses or --resume without out).
MonteCarloRun run_montecarlo(const MonteCarloEvaluator& evaluator, const MonteCarloRunOptions& options);

}  // namespace formpursuit
