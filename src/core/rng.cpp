#include "formpursuit/core/rng.hpp"

#include <cmath>
#include <numbers>

namespace formpursuit {

std::uint64_t splitmix64(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

std::uint64_t counter_bits(std::uint64_t seed, std::uint64_t sample, std::uint64_t stream, std::uint64_t counter) {
  // Each stage mixes the next input into a bijective hash of the previous ones; stream and
  // counter share a word (the odd multiplier keeps (stream, counter in {0, 1}) pairs apart).
  std::uint64_t h = splitmix64(seed);
  h = splitmix64(h ^ sample);
  return splitmix64(h ^ (stream * 0xd1b54a32d192ed03ULL + counter));
}

double counter_uniform(std::uint64_t seed, std::uint64_t sample, std::uint64_t stream, std::uint64_t counter) {
  const std::uint64_t top = counter_bits(seed, sample, stream, counter) >> 11;  // 53 bits
  return (static_cast<double>(top) + 0.5) * 0x1.0p-53;
}

double box_muller(double u1, double u2) {
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * std::numbers::pi * u2);
}

std::uint64_t SplitMix64::next() {
  const std::uint64_t bits = splitmix64(state_);  // splitmix64 adds the increment itself
  state_ += 0x9e3779b97f4a7c15ULL;
  return bits;
}

double SplitMix64::uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }

std::uint64_t SplitMix64::below(std::uint64_t n) {
  return static_cast<std::uint64_t>((static_cast<unsigned __int128>(next()) * n) >> 64);
}

}  // namespace formpursuit
