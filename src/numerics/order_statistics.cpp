#include "formpursuit/numerics/order_statistics.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <limits>
#include <map>
#include <stdexcept>

#include "formpursuit/core/output_file.hpp"

namespace formpursuit {
namespace {

constexpr std::uint64_t kSignBit = std::uint64_t{1} << 63;
constexpr int kDigitBits = 16;
constexpr std::size_t kBuckets = std::size_t{1} << kDigitBits;
constexpr int kPasses = 64 / kDigitBits;

/// The order-preserving key of a double's bits (see the header).
std::uint64_t key_of(double v) {
  const auto b = std::bit_cast<std::uint64_t>(v);
  return (b & kSignBit) ? ~b : (b | kSignBit);
}

double value_of(std::uint64_t key) { return std::bit_cast<double>((key & kSignBit) ? (key & ~kSignBit) : ~key); }

}  // namespace

double quantile_from_sorted(std::span<const double> sorted, double p) {
  if (sorted.empty()) return std::numeric_limits<double>::quiet_NaN();
  const double h = p * static_cast<double>(sorted.size() - 1);
  const auto lo = static_cast<std::size_t>(std::floor(h));
  if (lo + 1 >= sorted.size()) return sorted.back();
  return sorted[lo] + (h - static_cast<double>(lo)) * (sorted[lo + 1] - sorted[lo]);
}

OrderStatistics::OrderStatistics(std::size_t memory_values) : memory_values_(std::max<std::size_t>(memory_values, 1)) {}
OrderStatistics::~OrderStatistics() = default;
OrderStatistics::OrderStatistics(OrderStatistics&&) noexcept = default;
OrderStatistics& OrderStatistics::operator=(OrderStatistics&&) noexcept = default;

void OrderStatistics::add(double value) {
  if (std::isnan(value)) throw std::invalid_argument("OrderStatistics::add: a NaN has no rank");
  if (buffer_.size() == memory_values_) {
    if (!file_) file_ = std::make_unique<ScratchFile>();
    file_->append(buffer_.data(), buffer_.size() * sizeof(double));
    buffer_.clear();
  }
  if (buffer_.capacity() == 0) buffer_.reserve(std::min<std::size_t>(memory_values_, 1024));
  buffer_.push_back(value);
  ++count_;
}

template <class Visit>
void OrderStatistics::for_each_block(Visit&& visit) const {
  if (file_) {
    std::vector<double> block(memory_values_);
    const std::uint64_t bytes = file_->size();
    for (std::uint64_t offset = 0; offset < bytes;) {
      const std::size_t want = static_cast<std::size_t>(std::min<std::uint64_t>(bytes - offset, block.size() * sizeof(double)));
      const std::size_t got = file_->read(offset, block.data(), want);
      if (got != want || got % sizeof(double) != 0)
        throw std::runtime_error("cannot read a temporary file in " + file_->directory() + ": it is shorter than written");
      visit(std::span<const double>(block.data(), got / sizeof(double)));
      offset += got;
    }
  }
  visit(std::span<const double>(buffer_));
}

std::vector<double> OrderStatistics::select(std::span<const std::uint64_t> ranks) const {
  for (const std::uint64_t r : ranks)
    if (r >= count_) throw std::out_of_range("OrderStatistics::select: rank " + std::to_string(r) + " of " + std::to_string(count_) + " values");
  std::vector<double> out(ranks.size());
  if (ranks.empty()) return out;
  if (!file_) {  // everything in memory: sort a copy by key (the same order, -0 before +0)
    std::vector<std::uint64_t> keys(buffer_.size());
    std::transform(buffer_.begin(), buffer_.end(), keys.begin(), key_of);
    std::sort(keys.begin(), keys.end());
    for (std::size_t i = 0; i < ranks.size(); ++i) out[i] = value_of(keys[ranks[i]]);
    return out;
  }
  // Radix selection, kMaxRanksPerRound ranks at a time (so at most that many histograms).
  for (std::size_t first = 0; first < ranks.size(); first += kMaxRanksPerRound) {
    const std::size_t n = std::min(kMaxRanksPerRound, ranks.size() - first);
    const std::vector<double> got = select_round(ranks.subspan(first, n));
    std::copy(got.begin(), got.end(), out.begin() + static_cast<std::ptrdiff_t>(first));
  }
  return out;
}

std::vector<double> OrderStatistics::select_round(std::span<const std::uint64_t> ranks) const {
  // Each asked rank follows a path: the key bits fixed so far (`prefix`, the top `pass * 16`
  // bits) and its rank among the values with that prefix. Ranks on the same path share one
  // histogram per pass.
  struct Target {
    std::uint64_t prefix{0};
    std::uint64_t rank{0};
  };
  std::vector<double> out(ranks.size());
  std::vector<Target> targets(ranks.size());
  for (std::size_t i = 0; i < ranks.size(); ++i) targets[i].rank = ranks[i];
  for (int pass = 0; pass < kPasses; ++pass) {
    const int shift = 64 - kDigitBits * (pass + 1);  // the digit of this pass: bits [shift, shift + 16)
    std::map<std::uint64_t, std::vector<std::uint64_t>> histograms;  // prefix -> bucket counts
    for (const Target& t : targets) histograms.try_emplace(t.prefix);
    for (auto& [prefix, h] : histograms) h.assign(kBuckets, 0);
    const bool single = histograms.size() == 1;
    auto& only = histograms.begin()->second;
    const std::uint64_t only_prefix = histograms.begin()->first;
    for_each_block([&](std::span<const double> block) {
      for (const double v : block) {
        const std::uint64_t key = key_of(v);
        const std::uint64_t prefix = pass == 0 ? 0 : key >> (shift + kDigitBits);
        const std::size_t digit = static_cast<std::size_t>((key >> shift) & (kBuckets - 1));
        if (single) {
          if (prefix == only_prefix) ++only[digit];
        } else if (const auto it = histograms.find(prefix); it != histograms.end()) {
          ++it->second[digit];
        }
      }
    });
    for (Target& t : targets) {
      const auto& h = histograms.at(t.prefix);
      std::size_t digit = 0;
      while (t.rank >= h[digit]) t.rank -= h[digit++];  // the rank lies inside this group, so it ends
      t.prefix = (t.prefix << kDigitBits) | digit;
    }
  }
  for (std::size_t i = 0; i < ranks.size(); ++i) out[i] = value_of(targets[i].prefix);
  return out;
}

std::vector<double> OrderStatistics::quantiles(std::span<const double> ps) const {
  std::vector<double> out(ps.size(), std::numeric_limits<double>::quiet_NaN());
  if (count_ == 0) return out;
  // The order statistics each p needs (lo and lo + 1 of quantile_from_sorted), then the
  // same formula on them.
  std::vector<std::uint64_t> ranks;
  for (const double p : ps) {
    const double h = p * static_cast<double>(count_ - 1);
    const auto lo = static_cast<std::uint64_t>(std::floor(h));
    ranks.push_back(std::min(lo, count_ - 1));
    ranks.push_back(std::min(lo + 1, count_ - 1));
  }
  const std::vector<double> x = select(ranks);
  for (std::size_t i = 0; i < ps.size(); ++i) {
    const double a = x[2 * i], b = x[2 * i + 1];
    const double h = ps[i] * static_cast<double>(count_ - 1);
    const auto lo = static_cast<std::uint64_t>(std::floor(h));
    out[i] = lo + 1 >= count_ ? b : a + (h - static_cast<double>(lo)) * (b - a);
  }
  return out;
}

}  // namespace formpursuit
