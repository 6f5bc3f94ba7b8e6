// Exact order statistics in bounded memory (numerics/order_statistics.hpp): the radix
// selection over a scratch file gives the same bits as sorting everything in memory.

#include "formpursuit/numerics/order_statistics.hpp"

#include <gtest/gtest.h>
#include <malloc.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <stdexcept>
#include <vector>

#include "formpursuit/batch/montecarlo.hpp"

namespace formpursuit {
namespace {

std::uint64_t bits(double v) { return std::bit_cast<std::uint64_t>(v); }

/// Random values with many ties, both signs, both zeros, both infinities, subnormals and a
/// spread of exponents (so the radix passes split at every digit).
std::vector<double> hostile_values(std::size_t n, std::uint32_t seed) {
  std::mt19937_64 gen(seed);
  std::uniform_int_distribution<int> kind(0, 9);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  std::uniform_int_distribution<int> exponent(-1074, 1023);
  constexpr double inf = std::numeric_limits<double>::infinity();
  const double ties[] = {0.0, -0.0, 1.0, -1.0, 0.5, inf, -inf, 0.33023400000000001};
  std::vector<double> v;
  for (std::size_t i = 0; i < n; ++i) {
    switch (kind(gen)) {
      case 0: case 1: case 2: v.push_back(ties[gen() % 8]); break;
      case 3: v.push_back(std::ldexp(unit(gen), exponent(gen))); break;  // any magnitude, subnormals too
      case 4: v.push_back(std::numeric_limits<double>::denorm_min() * static_cast<double>(gen() % 5)); break;
      default: v.push_back(unit(gen) * 3.0); break;
    }
  }
  return v;
}

TEST(OrderStatistics, SpilledSelectionEqualsSortingBitForBit) {
  for (const std::uint32_t seed : {1u, 2u, 3u}) {
    const std::vector<double> v = hostile_values(5000, seed);
    OrderStatistics stats(64);  // 64 values in memory: ~78 spilled blocks and a partial tail
    for (double x : v) stats.add(x);
    ASSERT_TRUE(stats.spilled());
    ASSERT_EQ(stats.size(), v.size());
    // The reference: sort by value, and by bits within ties of -0 and +0 (the documented order).
    std::vector<double> sorted = v;
    std::sort(sorted.begin(), sorted.end(), [](double a, double b) {
      return a < b || (a == b && std::signbit(a) && !std::signbit(b));
    });
    // Both ends, every 61st rank, and random ones, asked in no particular order (several
    // rounds of kMaxRanksPerRound ranks).
    std::vector<std::uint64_t> ranks{v.size() - 1, 0, 1, v.size() - 2};
    for (std::size_t k = 3; k < v.size(); k += 61) ranks.push_back(k);
    std::mt19937_64 pick(seed);
    for (int k = 0; k < 20; ++k) ranks.push_back(pick() % v.size());
    std::shuffle(ranks.begin(), ranks.end(), pick);
    const std::vector<double> got = stats.select(ranks);
    for (std::size_t i = 0; i < ranks.size(); ++i) ASSERT_EQ(bits(got[i]), bits(sorted[ranks[i]])) << "rank " << ranks[i];
  }
}

TEST(OrderStatistics, QuantilesEqualTheInMemoryOnesBitForBit) {
  const std::vector<double> ps{0.0, 0.05, 0.25, 0.5, 0.75, 0.95, 0.999, 1.0};
  for (const std::size_t n : {1u, 2u, 3u, 17u, 1000u, 4097u}) {
    for (const std::uint32_t seed : {7u, 8u}) {
      const std::vector<double> v = hostile_values(n, seed);
      std::vector<double> sorted = v;
      std::sort(sorted.begin(), sorted.end());  // what SummaryAccumulator did before: operator<
      for (const std::size_t memory : {std::size_t{1}, std::size_t{5}, std::size_t{64}, OrderStatistics::kDefaultMemoryValues}) {
        OrderStatistics stats(memory);
        for (double x : v) stats.add(x);
        const std::vector<double> q = stats.quantiles(ps);
        for (std::size_t i = 0; i < ps.size(); ++i) {
          const double expected = quantile_from_sorted(sorted, ps[i]);
          // Bit for bit (nan where the interpolation meets inf - inf, in both).
          if (std::isnan(expected)) EXPECT_TRUE(std::isnan(q[i])) << "n " << n << " p " << ps[i];
          else EXPECT_EQ(bits(q[i]), bits(expected)) << "n " << n << " memory " << memory << " p " << ps[i];
        }
      }
    }
  }
}

TEST(OrderStatistics, QuantileDoesNotDependOnTheOrderOfSignedZeros) {
  // A sort by operator< may put -0 and +0 either way round: the quantile is the same bits.
  const std::vector<std::vector<double>> orders{{-1.0, -0.0, 0.0, 2.0}, {-1.0, 0.0, -0.0, 2.0}};
  for (const double p : {0.2, 1.0 / 3.0, 0.5, 0.6, 2.0 / 3.0, 0.9})
    EXPECT_EQ(bits(quantile_from_sorted(orders[0], p)), bits(quantile_from_sorted(orders[1], p))) << p;
  const std::vector<double> zeros_a{-0.0, -0.0, 0.0}, zeros_b{0.0, -0.0, -0.0};
  for (const double p : {0.0, 0.25, 0.5, 0.75}) EXPECT_EQ(bits(quantile_from_sorted(zeros_a, p)), bits(quantile_from_sorted(zeros_b, p)));
}

TEST(OrderStatistics, RefusesNanAndRanksOutOfRange) {
  OrderStatistics stats(4);
  EXPECT_THROW(stats.add(std::nan("")), std::invalid_argument);
  const std::vector<double> none = stats.quantiles(std::vector<double>{0.5});
  EXPECT_TRUE(std::isnan(none[0]));
  for (int i = 0; i < 10; ++i) stats.add(i);
  const std::uint64_t too_far[] = {10};
  EXPECT_THROW(stats.select(too_far), std::out_of_range);
  const std::uint64_t last[] = {9, 0};
  EXPECT_EQ(stats.select(last), (std::vector<double>{9.0, 0.0}));
}

TEST(OrderStatistics, HeapDoesNotGrowWithTheNumberOfValues) {
  // The old summary kept a vector of every margin: 8 MB here. Now the heap holds the 512 KiB
  // buffer (and the selection's 512 KiB histograms and read block only while selecting):
  // a 2 MB bound leaves room for allocator slack. (Under ASan, glibc's mallinfo2 does not see
  // ASan's heap and the check is vacuous; the Release build runs it.)
  const auto heap = [] { return static_cast<long long>(mallinfo2().uordblks); };
  const long long before = heap();
  SummaryAccumulator acc;
  for (std::uint64_t k = 0; k < 1000000; ++k) acc.add({k, -1.0 - static_cast<double>(k % 977) * 1e-3, true});
  EXPECT_LT(heap() - before, 2'000'000);
  const MonteCarloSummary s = acc.finish();
  EXPECT_EQ(s.samples, 1000000u);
  // Margins 1 + j/1000 for j = k mod 977: the median of 1e6 such values, by counting.
  std::vector<double> all;
  all.reserve(1000000);
  for (std::uint64_t k = 0; k < 1000000; ++k) all.push_back(-(-1.0 - static_cast<double>(k % 977) * 1e-3));
  std::sort(all.begin(), all.end());
  EXPECT_EQ(bits(s.margin_q05), bits(quantile_from_sorted(all, 0.05)));
  EXPECT_EQ(bits(s.margin_q50), bits(quantile_from_sorted(all, 0.50)));
  EXPECT_EQ(bits(s.margin_q95), bits(quantile_from_sorted(all, 0.95)));
}

}  // namespace
}  // namespace formpursuit
