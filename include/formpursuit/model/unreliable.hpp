#pragma once
/// @file
/// Unreliable links, delays and sensor noise of the sampled-data law (model.md sections 11
/// and 12, extensions.md section 3): the scenario's optional `links` and `noise` blocks, which
/// the command line's --loss, --loss-policy, --delay-samples, --link-seed, --noise-p,
/// --noise-v, --noise-seed override. Both need the sampled law (a sample period); the
/// propagation is in loop/unreliable_links.hpp.

#include <array>
#include <cstdint>
#include <optional>

#include "formpursuit/core/enum_names.hpp"

namespace formpursuit {

/// What drone i does at a sample whose message from j was lost (model.md section 11):
/// omit = leave j's term out of both of i's sums; hold = use the last message received from j
/// (before any arrived: j's message at k = 0).
enum class LossPolicy { omit, hold };

/// "omit", "hold".
inline constexpr std::array<EnumName<LossPolicy>, 2> kLossPolicyNames{
    {{LossPolicy::omit, "omit"}, {LossPolicy::hold, "hold"}}};
constexpr const auto& enum_table(LossPolicy) { return kLossPolicyNames; }

/// The `links` block: Bernoulli loss per link per sample (the message link e would deliver
/// at sample k is lost iff U(seed, k, 1 + e, 0) < loss) and a constant delay of
/// delay_samples samples (at sample k the message of k - d, of k = 0 while k - d < 0).
struct LinkSettings {
  double loss{0.0};                       ///< p_loss in [0, 1]
  LossPolicy policy{LossPolicy::omit};
  long delay_samples{0};                  ///< d >= 0 (ranges::delay_samples)
  std::uint64_t seed{1};
  /// True when the links change nothing: no loss and no delay (the lossless sampled law).
  bool reliable() const { return loss == 0.0 && delay_samples == 0; }
};

/// The `noise` block: N(0, sigma_p^2) per axis per sample on every relative-position
/// measurement (each link's p_j - p_i, each seer's p_i - r0) and N(0, sigma_v^2) on each
/// drone's own velocity v_i (streams: docs/sampled-data.md section 5).
struct NoiseSettings {
  double sigma_p{0.0};  ///< m, >= 0
  double sigma_v{0.0};  ///< m/s, >= 0
  std::uint64_t seed{1};
  bool silent() const { return sigma_p == 0.0 && sigma_v == 0.0; }
};

/// Command-line (or Python keyword) values for the `links` block; unset ones keep the file's.
struct LinkOverrides {
  std::optional<double> loss;
  std::optional<LossPolicy> policy;
  std::optional<long> delay_samples;
  std::optional<std::uint64_t> seed;
  bool any() const { return loss || policy || delay_samples || seed; }
};

/// Command-line values for the `noise` block; unset ones keep the file's.
struct NoiseOverrides {
  std::optional<double> sigma_p, sigma_v;
  std::optional<std::uint64_t> seed;
  bool any() const { return sigma_p || sigma_v || seed; }
};

/// The run's links: the file's block with the overrides applied (a block at its defaults when
/// the file has none); nullopt when neither gives anything. An option overrides the file.
inline std::optional<LinkSettings> merge_links(const std::optional<LinkSettings>& file, const LinkOverrides& o) {
  if (!o.any()) return file;
  LinkSettings l = file.value_or(LinkSettings{});
  if (o.loss) l.loss = *o.loss;
  if (o.policy) l.policy = *o.policy;
  if (o.delay_samples) l.delay_samples = *o.delay_samples;
  if (o.seed) l.seed = *o.seed;
  return l;
}

/// The run's noise, as merge_links.
inline std::optional<NoiseSettings> merge_noise(const std::optional<NoiseSettings>& file, const NoiseOverrides& o) {
  if (!o.any()) return file;
  NoiseSettings n = file.value_or(NoiseSettings{});
  if (o.sigma_p) n.sigma_p = *o.sigma_p;
  if (o.sigma_v) n.sigma_v = *o.sigma_v;
  if (o.seed) n.seed = *o.seed;
  return n;
}

}  // namespace formpursuit
