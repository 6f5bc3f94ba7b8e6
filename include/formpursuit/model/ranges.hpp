#pragma once
/// @file
/// Ranges: the one table of the numeric settings a user can give, in the scenario file and on
/// the command line, with their bounds and wording. The scenario parser (exit 3, the JSON path)
/// and the command-line options (exit 2, the option's name) both check a value here, so that
/// the same value gets the same verdict and the same words from either place: only the name in
/// front differs (`simulation.rtol: expected ...` / `--rtol: expected ...`).
/// docs/interface.md ("Bounds") lists this table.

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

#include "formpursuit/core/limits.hpp"

namespace formpursuit {

/// The bounds of one real-valued setting: lo < x < hi, with each bound closed (allowed) or
/// open (excluded); +-inf as a value only where `allow_infinity` (a bound at +-inf is then
/// closed). NaN is never in range.
struct RealRange {
  std::string_view file;    ///< the key in the scenario file ("simulation.rtol"), "" if none
  std::string_view option;  ///< the command-line option ("--rtol"), "" if none
  double lo;
  bool lo_open;
  double hi;
  bool hi_open;
  bool allow_infinity;   ///< `inf` is a meaningful value (it switches a feature off)
  std::string_view fix;  ///< the reason or fix, appended to a refusal after "; " ("" for none)
};

/// The bounds of one whole-number setting (a count, a seed): lo <= n <= hi.
struct CountRange {
  std::string_view option;  ///< "--samples"
  std::uint64_t lo;
  std::uint64_t hi;
  std::string_view what;  ///< what is counted, for --help and the docs
};

namespace ranges {
inline constexpr double kInfinity = __builtin_huge_val();

// The scenario's `simulation` block and the `simulate` options that override it.
inline constexpr RealRange t_end{"simulation.t_end", "--t-end", 0.0, true, kInfinity, true, false,
                                 "the simulated horizon must be > 0 s"};
inline constexpr RealRange dt{"simulation.dt", "--dt", 0.0, true, kInfinity, true, false,
                              "the output step must be > 0 s"};
/// Below 1e-15 the relative tolerance asks for more than double precision (eps = 2.2e-16) can
/// give: CVODE would shrink its step without end.
inline constexpr RealRange rtol{"simulation.rtol", "--rtol", 1e-15, false, kInfinity, true, false,
                                "the integrator's relative tolerance must be >= 1e-15: below, it asks for more than "
                                "double precision can give"};
inline constexpr RealRange atol{"simulation.atol", "--atol", 0.0, true, kInfinity, true, false,
                                "the integrator's absolute tolerance must be > 0"};
/// `--sample-period` (analyze, simulate): kMinSamplePeriod of loop/sampled_data.hpp.
inline constexpr RealRange sample_period{"simulation.sample_period", "--sample-period", 1e-9, false, kInfinity, true, false,
                                         "the sample period is in s, at least 1e-9 s"};

/// Actuator limit (model.md section 12): `limits.u_max`, a drone's `u_max`, `--u-max`; inf: none.
inline constexpr RealRange u_max{"limits.u_max", "--u-max", 0.0, true, kInfinity, false, true,
                                 "the actuator limit is in m/s^2 per axis, > 0 (inf: no limit)"};
/// Inner-loop lag (model.md section 12): `inner_loop.tau`, a drone's `tau`, `--tau`; 0: none.
inline constexpr RealRange tau{"inner_loop.tau", "--tau", 0.0, false, kInfinity, true, false,
                               "the inner-loop lag is in s, >= 0 (0: no lag)"};
// The `links` and `noise` blocks of the sampled law (model/unreliable.hpp) and their options.
inline constexpr RealRange loss{"links.loss", "--loss", 0.0, false, 1.0, false, false,
                                "the loss probability per link and sample is in [0, 1]"};
inline constexpr RealRange sigma_p{"noise.sigma_p", "--noise-p", 0.0, false, kInfinity, true, false,
                                   "the relative-position noise's standard deviation is in m, >= 0 (0: none)"};
inline constexpr RealRange sigma_v{"noise.sigma_v", "--noise-v", 0.0, false, kInfinity, true, false,
                                   "the velocity noise's standard deviation is in m/s, >= 0 (0: none)"};

// Scenario values (per drone and per edge: the path names the drone or the edge).
inline constexpr RealRange k_nominal{"drones[k].k_nominal", "", 0.0, true, kInfinity, true, false,
                                     "the nominal damping k_i* must be > 0 (put a deviation into \"w\")"};
inline constexpr RealRange w{"drones[k].w", "", -kInfinity, true, kInfinity, true, false, ""};
inline constexpr RealRange weight{"edges[k].weight", "", 0.0, true, kInfinity, true, false,
                                  "remove the edge instead of giving it weight 0"};
inline constexpr RealRange mu_eta{"gains.mu_eta", "", 0.0, true, kInfinity, true, false,
                                  "the position-estimator gain mu_eta must be > 0"};
inline constexpr RealRange mu_theta{"gains.mu_theta", "", 0.0, true, kInfinity, true, false,
                                    "the target-estimator gain mu_theta must be > 0 (and > 1/delta(L1) for the "
                                    "sufficient condition)"};

// Command-line only.
inline constexpr RealRange w_min{"", "--w-min", -kInfinity, true, kInfinity, true, false, ""};
inline constexpr RealRange w_max{"", "--w-max", -kInfinity, true, kInfinity, true, false, ""};
inline constexpr RealRange sweep_from{"", "--from", -kInfinity, true, kInfinity, true, false, ""};
inline constexpr RealRange sweep_to{"", "--to", -kInfinity, true, kInfinity, true, false, ""};

/// Every real-valued setting, for the docs and the tests.
inline constexpr std::array<const RealRange*, 19> kAll{&t_end,     &dt,     &rtol,       &atol,    &sample_period, &u_max, &tau,
                                                      &loss,      &sigma_p, &sigma_v,
                                                      &k_nominal, &w,      &weight,     &mu_eta,  &mu_theta,
                                                      &w_min,     &w_max,  &sweep_from, &sweep_to};

// Counts (core/limits.hpp holds the bounds; these name them for the options).
inline constexpr CountRange samples{"--samples", 1, kMaxSamples, "Monte-Carlo samples (kMaxSamples)"};
inline constexpr CountRange sweep_count{"--count", 1, static_cast<std::uint64_t>(kMaxSweepPoints),
                                        "sweep points (kMaxSweepPoints)"};
inline constexpr CountRange curve_points{"--curve-points", 2, static_cast<std::uint64_t>(kMaxCurvePoints),
                                         "grid points of robust --curve (kMaxCurvePoints)"};
inline constexpr CountRange threads{"--threads", 0, kMaxThreads, "worker threads, 0: every core (kMaxThreads)"};
inline constexpr CountRange seed{"--seed", 0, UINT64_MAX, "seeds of montecarlo and generate"};
/// links.delay_samples / --delay-samples: a constant delay of d samples. The bound keeps the
/// lifted loop of the delay margin (d past messages of every drone as states) and the message
/// history of a run finite; 10000 samples are 100 s at the paper's T = 0.01 s.
inline constexpr CountRange delay_samples{"--delay-samples", 0, 10000, "samples of link delay (links.delay_samples)"};
inline constexpr CountRange link_seed{"--link-seed", 0, UINT64_MAX, "seed of the link losses (links.seed)"};
inline constexpr CountRange noise_seed{"--noise-seed", 0, UINT64_MAX, "seed of the sensor noise (noise.seed)"};
/// generate --drones (kMaxGeneratedDrones of model/generate.hpp) and --seers (at most N).
inline constexpr CountRange generate_drones{"--drones", 1, 1000000, "drones of generate (kMaxGeneratedDrones)"};
inline constexpr CountRange generate_seers{"--seers", 1, 1000000, "seers of generate (at most --drones)"};
}  // namespace ranges

/// "a positive number (> 0)", "a number >= 1e-15", "a finite number", "a number in [a, b)",
/// with "(or inf)" where infinity is allowed: the `expected ...` part of every refusal.
std::string range_expectation(const RealRange& range);

/// True if `value` lies in the range (NaN never does; +-inf only with allow_infinity).
bool in_range(const RealRange& range, double value);

/// The refusal of `value`: "expected <range_expectation>, got <value>[; <fix>]", or nullopt
/// when the value is in range. The caller puts the name in front (the JSON path, exit 3; the
/// option, exit 2).
std::optional<std::string> range_violation(const RealRange& range, double value);

/// The command line's reading of `text` for `range`: parse_decimal (strict: decimal only, no
/// hexadecimal, no trailing junk, inf only where allowed), then range_violation.
/// @return the refusal ("expected <range_expectation>, got '<text>'" when the text is not a
///         decimal number) or nullopt; `value` receives the number when there is one.
std::optional<std::string> option_text_violation(const RealRange& range, std::string_view text, double* value = nullptr);

/// The refusal of a count's text: digits only, lo <= n <= hi ("expected a whole number
/// 1 .. 1000000, got '1e9'"), or nullopt.
std::optional<std::string> count_text_violation(const CountRange& range, std::string_view text);

/// The cross-field rule of the output grid, the same in the file and on the command line:
/// dt <= t_end, and t_end / dt at most kMaxOutputSteps (core/limits.hpp). Both values are
/// already in their ranges.
/// @return "expected dt <= t_end (T), got D" or "t_end / dt = S output steps; at most
///         10000000 are supported (raise dt)", or nullopt.
std::optional<std::string> output_grid_violation(double t_end, double dt);

}  // namespace formpursuit
