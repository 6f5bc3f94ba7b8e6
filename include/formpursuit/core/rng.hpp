#pragma once
/// @file
/// Random numbers: the one generator of the library, SplitMix64, identical on every platform
/// (no std distribution is used anywhere: their output is implementation-defined).
///
/// Two ways to use it:
///   - counter-based (Monte Carlo, and the streams of later seeded features): a draw is a pure
///     function of (seed, sample, stream, counter), so a row depends only on its index and the
///     output is byte-identical for any thread or rank count;
///   - sequential (SplitMix64 class, `generate`): one stream from a seed.

#include <cstdint>

namespace formpursuit {

/// SplitMix64's finaliser (a bijection of 64-bit words with good avalanche).
std::uint64_t splitmix64(std::uint64_t x);
/// 64 random bits that depend only on (seed, sample, stream, counter): chained SplitMix64.
std::uint64_t counter_bits(std::uint64_t seed, std::uint64_t sample, std::uint64_t stream, std::uint64_t counter);
/// A uniform double in the open interval (0, 1): the top 53 bits, offset by half a step.
double counter_uniform(std::uint64_t seed, std::uint64_t sample, std::uint64_t stream, std::uint64_t counter);
/// Standard normal by Box-Muller: sqrt(-2 ln u1) cos(2 pi u2), u1, u2 in (0, 1). Our own
/// transformation (std::normal_distribution's output is implementation-defined).
double box_muller(double u1, double u2);

/// SplitMix64 (Steele, Lea, Flood 2014) as a sequential generator: next() = splitmix64(state),
/// then state advances by the golden-ratio increment (Vigna's splitmix64.c). For `generate`.
class SplitMix64 {
 public:
  explicit SplitMix64(std::uint64_t seed) : state_(seed) {}
  /// The next 64 random bits.
  std::uint64_t next();
  /// Uniform in [0, 1) with 53 random bits.
  double uniform();
  /// Uniform in [lo, hi).
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  /// Uniform integer in [0, n) (n >= 1), by multiply-shift (bias < n / 2^64).
  std::uint64_t below(std::uint64_t n);

 private:
  std::uint64_t state_;
};

}  // namespace formpursuit
