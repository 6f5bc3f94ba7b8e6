#pragma once
/// @file
/// Sweep: one parameter (w_<id>, w, mu_eta, mu_theta, the sample period T, the sampled law's
/// loss, delay, sigma_p, or a switching signal's period or dwell) over equally
/// spaced values (or the values a caller gives), with at each point every drone's abscissa, the network abscissa and
/// stable = (network abscissa < 0), optionally a simulation; run as a batch (batch_run.hpp:
/// the CSV appended as points finish, --resume, ranks), one point per chunk.

#include <cstdint>
#include <functional>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "formpursuit/batch/batch_run.hpp"
#include "formpursuit/batch/simulation_metrics.hpp"
#include "formpursuit/certify/certification.hpp"
#include "formpursuit/certify/robustness.hpp"

namespace formpursuit {

/// The swept quantity: every w_i, one drone's w_i, mu_eta, mu_theta or the sample period.
struct SweepParameter {
  /// loss, delay, sigma_p: the sampled law's links.loss, links.delay_samples (whole numbers)
  /// and noise.sigma_p at the scenario's simulation.sample_period (docs/sampled-data.md 5-7).
  /// period, dwell: the switching signal's time scale (model.md section 10; docs/simulation.md):
  /// a periodic schedule rescaled to the value, every interval in proportion
  /// (with_switch_period), or random switching's dwell time (with_switch_dwell).
  /// tau: every drone's inner-loop lag (model.md section 12); a point's drone abscissae are
  /// those of Abar_ci(w_i, tau) (design/lag.hpp).
  /// u_max: every drone's actuator limit (m/s^2 per axis, +inf: none; model.md section 12,
  /// model/input_limit.hpp). The limit leaves the linear certificate unchanged: a point's
  /// abscissae and stable are the base scenario's (the same at every point, as for dwell);
  /// only the run (needs simulate) depends on it.
  enum class Kind { all_w, one_w, mu_eta, mu_theta, sample_period, loss, delay, sigma_p, period, dwell, tau, u_max } kind{Kind::all_w};
  std::size_t drone{0};  ///< index into Scenario::drones for one_w

  /// loss, delay or sigma_p: a setting of the sampled law at the file's sample period.
  bool unreliable() const { return kind == Kind::loss || kind == Kind::delay || kind == Kind::sigma_p; }
  /// period or dwell: a setting of the switching signal.
  bool switching() const { return kind == Kind::period || kind == Kind::dwell; }

  /// `w`, `w_<id>`, `mu_eta`, `mu_theta`, `T`, `loss`, `delay`, `sigma_p`, `period`, `dwell`, `tau` or `u_max`.
  /// @throws UsageError naming --param: unknown name, malformed id, or no drone with that id.
  static SweepParameter parse(const std::string& name, const Scenario& scenario);
};

struct SweepSpec {
  std::string param;  ///< as SweepParameter::parse takes it
  double from{0.0};
  double to{0.0};
  int count{0};       ///< values from `from` to `to`, both included (1: `from` alone)
  bool simulate{false};
  /// With simulate: run a base design that is not certified, and simulate points whose design
  /// is not certified (require_certified_base, simulation_metrics).
  bool force{false};
  /// When not empty: the swept values themselves, in this order (any finite numbers, repeats
  /// allowed, 1 .. kMaxSweepPoints of them; for u_max also +inf, no limit), instead of from,
  /// to and count (then unused).
  std::vector<double> values{};
};

/// --param T: the spectral radii of the sampled loop's blocks at one period.
struct SweepRadii {
  double spectral{0.0};   ///< rho, the largest (neutral modes excluded)
  double consensus{0.0};  ///< of I - T mu_eta L
  double theta{0.0};      ///< of the Euler theta error
  std::vector<double> drones;
};

/// --param period: the exact certificate of the rescaled periodic schedule (certify/switched.hpp).
struct SweepSwitched {
  double rho_eta{0.0};    ///< largest |lambda| of M_eta other than the simple eigenvalue 1
  double rho_theta{0.0};  ///< spectral radius of M_theta
};

/// One point of the sweep: the numbers of its CSV row.
struct SweepPoint {
  double value{0.0};
  /// Each drone's abscissa of Abar_ci(w_i); for T the equivalent ln(radius) / T, so that
  /// stable still means network < 0. For period the network abscissa is the largest of the
  /// drones' and the rates ln(rho_eta) / P, ln(rho_theta) / P (stable = the periodic
  /// certificate's verdict); for dwell (no certificate) the reference graph's (the mean of
  /// the graphs, model/switching.hpp reference_edges), the same at every point; for u_max the
  /// base scenario's linear certificate, the same at every point (a limit is not in it).
  std::vector<double> drone_abscissa;
  double network_abscissa{0.0};
  bool stable{false};
  std::optional<SimulationMetrics> simulation;  ///< with simulate
  std::optional<SweepRadii> radii;              ///< --param T
  std::optional<SweepSwitched> switched;        ///< --param period
};

/// Evaluates the points of a sweep; the design (and for T the certificate) is computed once.
/// Immutable after construction: one instance serves every thread.
class SweepEvaluator {
 public:
  /// Checks, in this order: the parameter, count >= 1, finite from and to (given values: 1 ..
  /// kMaxSweepPoints of them, each finite), and for T every period >= kMinSamplePeriod and,
  /// with simulate, a divisor of the scenario's dt and t_end; for period / dwell a periodic
  /// schedule / random switching in the scenario, every value > 0, dwell only with simulate
  /// (random switching has no certificate), and with simulate at most kMaxSwitchingIntervals
  /// switching intervals per run; for u_max simulate, every value in ranges::u_max (> 0, +inf
  /// allowed) and no switching block (the saturated loop runs on one fixed graph). The switching parameters design on the reference graph
  /// (reference_scenario; the same at every point: rescaling keeps the time average).
  /// @throws UsageError for those; ScenarioError / DesignError from the nominal design;
  ///         UsageError for force without simulate; with simulate and without force,
  ///         DesignError if the base design is not certified (require_certified_base).
  SweepEvaluator(const Scenario& scenario, SweepSpec spec);

  std::uint64_t points() const { return values_.size(); }
  /// Value k: `from` + (to - from) k / (count - 1), exactly `to` for the last; or the given
  /// values[k].
  double value(std::uint64_t k) const { return values_.at(k); }
  /// Point k. `cancelled` is handed to the simulation (an interrupted one marks its metrics).
  SweepPoint evaluate(std::uint64_t k, const std::function<bool()>& cancelled = {}) const;

  /// `value,abscissa_<id>...,network_abscissa,stable` (+ `final_error,settling_time,peak_u,
  /// converged,rms_error` with simulate, + `spectral_radius,consensus_radius,theta_radius,
  /// radius_<id>...` for T, loss, delay, sigma_p, + `rho_eta,rho_theta` for period), with the
  /// newline.
  std::string header() const;
  std::size_t columns() const;
  /// The row's numbers in column order (stable as 1 or 0).
  std::vector<double> numbers(const SweepPoint& point) const;
  /// The point whose numbers these are (the inverse of numbers()).
  SweepPoint point(std::span<const double> numbers) const;
  /// The CSV row with the newline: every number round-trip exact (format_exact), stable 1 or 0.
  std::string row(const SweepPoint& point) const;

  bool sampled() const { return parameter_.kind == SweepParameter::Kind::sample_period; }
  /// The rows carry the sampled loop's radii: --param T, loss, delay, sigma_p. For delay the
  /// network radius is rho(T, d) of the delayed loop (exact); for loss and sigma_p it is the
  /// lossless sampled loop's (noise does not move it; with loss there is no exact radius).
  bool has_radii() const { return sampled() || parameter_.unreliable(); }
  /// The rows carry the periodic certificate's rho_eta, rho_theta: --param period.
  bool has_switched() const { return parameter_.kind == SweepParameter::Kind::period; }
  const SweepParameter& parameter() const { return parameter_; }
  const SweepSpec& spec() const { return spec_; }
  const NetworkModel& model() const { return model_; }
  /// --param T: the largest stable sample period (+inf if none up to 100 s is found).
  /// @throws std::logic_error for the other parameters.
  double largest_stable_period() const;

 private:
  SweepSpec spec_;
  SweepParameter parameter_;
  std::vector<double> values_;
  NetworkModel model_;
  std::optional<NetworkCertificate> certificate_;  ///< --param T, loss, delay, sigma_p; period (the reference graph's)
  std::optional<Scenario> switching_scenario_;     ///< a switching scenario as given (model_ is its reference)
};

/// The sweep as a batch of one point per chunk: the rows as text, their numbers as values; a
/// resumed row must have the columns, the value of its position (format_exact) and a 0/1
/// stable column; the first and last resumed rows are recomputed unless simulate.
BatchJob sweep_job(const SweepEvaluator& evaluator);

struct SweepRunOptions {
  unsigned threads{1};  ///< worker threads per rank
  std::string out;      ///< the CSV, appended and flushed as points finish; empty: none
  bool resume{false};   ///< complete an interrupted `out` instead of starting over
  std::function<bool()> cancelled;     ///< stops with a gap-free prefix (not under ranks)
  ChunkTransport* transport{nullptr};  ///< the ranks of a distributed run; null: one process
  std::function<void()> on_start;      ///< see BatchOptions
  /// Rank 0: every point in order, the resumed ones (decoded from the file) first.
  std::function<void(const SweepPoint&)> on_point;
};

struct SweepRun {
  BatchResult batch;
  bool complete{false};  ///< rank 0 has every point (not interrupted)
  std::uint64_t stable_points{0};
  std::optional<double> largest_stable_period;  ///< --param T, when complete
};

/// Runs the sweep (run_batch of sweep_job): the file is the same bytes for any thread or rank
/// count and after an interruption completed by --resume.
/// @throws as run_batch.
SweepRun run_sweep(const SweepEvaluator& evaluator, const SweepRunOptions& options);

}  // namespace formpursuit
