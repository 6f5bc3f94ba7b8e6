#pragma once
/// @file
/// Exact order statistics and quantiles of a stream of doubles in bounded memory.
///
/// Values are kept in memory up to a fixed count; beyond it they are spilled, block by block,
/// to an unlinked scratch file (core/output_file.hpp) and the order statistics are found by
/// radix selection over the values' bit patterns: a double's bits b map to the unsigned key
///     key(b) = ~b            if the sign bit is set,
///     key(b) = b | 2^63      otherwise,
/// which orders keys as -inf < ... < -0 < +0 < ... < +inf (NaN excluded), the order of `<`
/// on doubles with -0 placed just before +0. The k-th smallest key is found 16 bits at a time,
/// most significant first: one counting pass over the values per 16 bits (2^16 buckets) finds
/// the bucket holding rank k among the values that share the bits found so far, four passes
/// in all. The result is the k-th element of the sorted sequence, bit for bit (a sort by `<`
/// may order -0 and +0 either way; the quantile formula below gives the same result for
/// either order, see quantile_from_sorted).
///
/// Memory: at most `memory_values` doubles of buffer plus, while selecting, one 2^16-bucket
/// histogram (512 KiB) per distinct bucket path in flight (ranks are selected
/// kMaxRanksPerRound = 8 at a time: at most 4 MiB) and one read block of `memory_values`
/// doubles: independent of the number of values. Each round reads the values four times.

#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <vector>

namespace formpursuit {

class ScratchFile;

/// Quantile of sorted values by linear interpolation between order statistics: with
/// h = p (n - 1) and lo = floor(h), x[lo] + (h - lo) (x[lo + 1] - x[lo]) ("type 7"); x[n - 1]
/// when lo + 1 >= n; nan for no values. The result does not depend on how ties of -0 and +0
/// are ordered: x[lo] - the other zero is the same, and a zero x[lo] plus an exact zero
/// difference is +0 either way (round to nearest).
double quantile_from_sorted(std::span<const double> sorted, double p);

class OrderStatistics {
 public:
  /// Values kept in memory before the first spill (also the read block while selecting).
  static constexpr std::size_t kDefaultMemoryValues = std::size_t{1} << 16;  // 512 KiB
  /// Ranks selected together by one round of radix passes (one histogram each at most).
  static constexpr std::size_t kMaxRanksPerRound = 8;

  explicit OrderStatistics(std::size_t memory_values = kDefaultMemoryValues);
  ~OrderStatistics();
  OrderStatistics(OrderStatistics&&) noexcept;
  OrderStatistics& operator=(OrderStatistics&&) noexcept;

  /// Adds a value.
  /// @throws std::invalid_argument for a NaN (it has no rank); std::runtime_error if the
  ///         scratch file cannot be created or written.
  void add(double value);
  std::uint64_t size() const { return count_; }
  /// True once values went to the scratch file.
  bool spilled() const { return static_cast<bool>(file_); }

  /// The values of the given ranks (0-based: rank 0 is the smallest) of the sorted sequence,
  /// in the order asked.
  /// @throws std::out_of_range for a rank >= size(); std::runtime_error if the scratch file
  ///         cannot be read.
  std::vector<double> select(std::span<const std::uint64_t> ranks) const;
  /// quantile_from_sorted(sorted values, p) for each p (nan for each when empty), with the
  /// order statistics it needs selected in one go.
  std::vector<double> quantiles(std::span<const double> ps) const;

 private:
  /// Calls `visit(block)` for every value, in blocks (the file's, then the buffer).
  template <class Visit>
  void for_each_block(Visit&& visit) const;
  /// select() of at most kMaxRanksPerRound ranks from the scratch file and the buffer.
  std::vector<double> select_round(std::span<const std::uint64_t> ranks) const;

  std::size_t memory_values_;
  std::vector<double> buffer_;
  std::unique_ptr<ScratchFile> file_;
  std::uint64_t count_{0};
};

}  // namespace formpursuit
