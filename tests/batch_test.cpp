// The batch layer as library calls: the one engine (threads, ordered delivery, failures,
// cancellation), the rank partition over an in-process fake transport, and the Monte-Carlo
// and sweep runs (byte-identical files for any thread and rank count, --resume after a
// truncation, a refused resume).

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <condition_variable>
#include <deque>
#include <exception>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "formpursuit/batch/engine.hpp"
#include "formpursuit/batch/montecarlo.hpp"
#include "formpursuit/batch/resume_file.hpp"
#include "formpursuit/batch/sweep.hpp"
#include "formpursuit/core/errors.hpp"
#include "formpursuit/core/limits.hpp"
#include "formpursuit/core/output_file.hpp"
#include "test_util.hpp"

namespace formpursuit {
namespace {

/// A copy of a batch file comes with its digest file, as --resume needs it.
void copy_digest(const std::string& from, const std::string& to) {
  std::filesystem::copy_file(digest_path(from), digest_path(to), std::filesystem::copy_options::overwrite_existing);
}

using test::slurp;
using test::TempFile;

// ---------------------------------------------------------------------------------------
// A fake transport: P ranks on threads of this process, chunks through per-rank queues.

class FakeNetwork {
 public:
  explicit FakeNetwork(int size) : inbox_(static_cast<std::size_t>(size)) {}
  void post(int from, const Chunk& c) {
    std::lock_guard lock(mutex_);
    inbox_[static_cast<std::size_t>(from)].push_back(c);
    changed_.notify_all();
  }
  /// A rank failed: blocked and later receives throw instead of waiting forever (MPI would abort).
  void fail() {
    std::lock_guard lock(mutex_);
    failed_ = true;
    changed_.notify_all();
  }
  Chunk take(int from) {
    std::unique_lock lock(mutex_);
    auto& q = inbox_[static_cast<std::size_t>(from)];
    changed_.wait(lock, [&] { return !q.empty() || failed_; });
    if (q.empty()) throw std::runtime_error("fake transport: rank " + std::to_string(from) + " failed");
    Chunk c = std::move(q.front());
    q.pop_front();
    return c;
  }
  std::int64_t broadcast(int rank, std::int64_t value) {
    std::unique_lock lock(mutex_);
    if (rank == 0) root_value_ = value, changed_.notify_all();
    changed_.wait(lock, [&] { return root_value_.has_value() || failed_; });
    if (!root_value_) throw std::runtime_error("fake transport: rank 0 failed");
    return *root_value_;
  }

 private:
  std::mutex mutex_;
  std::condition_variable changed_;
  std::vector<std::deque<Chunk>> inbox_;
  std::optional<std::int64_t> root_value_;
  bool failed_{false};
};

class FakeRank final : public ChunkTransport {
 public:
  FakeRank(FakeNetwork& net, int rank, int size) : net_(net), rank_(rank), size_(size) {}
  int rank() const override { return rank_; }
  int size() const override { return size_; }
  void send(const Chunk& c) override { net_.post(rank_, c); }
  Chunk receive(int from) override { return net_.take(from); }
  std::int64_t broadcast(std::int64_t value) override { return net_.broadcast(rank_, value); }

 private:
  FakeNetwork& net_;
  int rank_, size_;
};

/// Runs body(transport) on `size` fake ranks (rank 0 on this thread) and rethrows a failure.
void on_ranks(int size, const std::function<void(ChunkTransport&)>& body) {
  FakeNetwork net(size);
  std::vector<std::exception_ptr> errors(static_cast<std::size_t>(size));
  std::vector<std::thread> others;
  for (int r = 1; r < size; ++r)
    others.emplace_back([&, r] {
      FakeRank t(net, r, size);
      try {
        body(t);
      } catch (...) {
        errors[static_cast<std::size_t>(r)] = std::current_exception();
        net.fail();
      }
    });
  FakeRank root(net, 0, size);
  try {
    body(root);
  } catch (...) {
    errors[0] = std::current_exception();
    net.fail();
  }
  for (auto& t : others) t.join();
  for (const auto& e : errors)
    if (e) std::rethrow_exception(e);
}

// ---------------------------------------------------------------------------------------
// The engine on a toy job: item k is the row "k\n" with the value k * k.

Chunk squares(std::uint64_t first, std::uint64_t last, const std::function<bool()>&) {
  Chunk c;
  c.first = first;
  for (std::uint64_t k = first; k < last; ++k, ++c.count) {
    c.text += std::to_string(k) + "\n";
    c.values.push_back(static_cast<double>(k * k));
  }
  return c;
}

std::string expected_rows(std::uint64_t begin, std::uint64_t end) {
  std::string s;
  for (std::uint64_t k = begin; k < end; ++k) s += std::to_string(k) + "\n";
  return s;
}

TEST(BatchEngine, DeliversEveryChunkInOrderForAnyThreadCount) {
  for (unsigned threads : {1u, 2u, 5u}) {
    EngineOptions o;
    o.begin = 3, o.end = 1000, o.threads = threads, o.chunk_size = 7;
    std::string text;
    std::uint64_t next = o.begin;
    const std::uint64_t n = run_chunks(squares, o, [&](Chunk&& c) {
      EXPECT_EQ(c.first, next);
      next += c.count;
      text += c.text;
    });
    EXPECT_EQ(n, 997u);
    EXPECT_EQ(text, expected_rows(3, 1000)) << threads << " threads";
  }
}

// A batch ending near 2^64 used to round its chunk count up through a wrapping sum and
// look empty (montecarlo --samples 2^64-1 ended "interrupted after 0" without a signal).
TEST(BatchEngine, ABatchEndingNearTwoToTheSixtyFourIsNotEmpty) {
  EngineOptions o;
  o.end = ~std::uint64_t{0};
  o.begin = o.end - 10;
  o.chunk_size = 256;
  std::uint64_t delivered = 0;
  const ChunkEvaluator count_only = [](std::uint64_t first, std::uint64_t last, const std::function<bool()>&) {
    Chunk c;
    c.first = first, c.count = last - first, c.complete = true;
    return c;
  };
  EXPECT_EQ(run_chunks(count_only, o, [&](Chunk&& c) { delivered += c.count; }), 10u);
  EXPECT_EQ(delivered, 10u);
}

TEST(BatchEngine, AFailedChunkIsReportedAfterEveryChunkBeforeIt) {
  const ChunkEvaluator failing = [](std::uint64_t first, std::uint64_t last, const std::function<bool()>& c) {
    if (first <= 40 && 40 < last) throw std::runtime_error("item 40");
    if (first <= 90 && 90 < last) throw std::runtime_error("item 90");
    return squares(first, last, c);
  };
  for (unsigned threads : {1u, 3u}) {
    EngineOptions o;
    o.end = 200, o.threads = threads, o.chunk_size = 10;
    std::string text;
    try {
      run_chunks(failing, o, [&](Chunk&& c) { text += c.text; });
      ADD_FAILURE() << "no exception";
    } catch (const std::runtime_error& e) {
      EXPECT_STREQ(e.what(), "item 40");  // the lowest failure, as a serial loop would see it
    }
    EXPECT_EQ(text, expected_rows(0, 40)) << threads << " threads";
  }
}

TEST(BatchEngine, CancellingKeepsAGapFreePrefix) {
  EngineOptions o;
  o.end = 1000000, o.threads = 2, o.chunk_size = 10;
  std::atomic<int> polls{0};
  o.cancelled = [&] { return ++polls > 50; };
  std::string text;
  const std::uint64_t n = run_chunks(squares, o, [&](Chunk&& c) { text += c.text; });
  EXPECT_LT(n, 1000000u);
  EXPECT_EQ(text, expected_rows(0, n));
}

TEST(BatchEngine, RanksMergeToTheSingleProcessSequence) {
  EngineOptions o;
  o.begin = 5, o.end = 777, o.threads = 2, o.chunk_size = 9;
  std::string one;
  run_chunks(squares, o, [&](Chunk&& c) { one += c.text; });
  for (int size : {1, 2, 3}) {
    std::string merged;
    std::vector<double> values;
    on_ranks(size, [&](ChunkTransport& t) {
      const std::uint64_t n = run_ranks(squares, o, &t, [&](Chunk&& c) {
        EXPECT_EQ(t.rank(), 0);
        merged += c.text;
        values.insert(values.end(), c.values.begin(), c.values.end());
      });
      EXPECT_EQ(n, t.rank() == 0 ? 772u : 0u);
    });
    EXPECT_EQ(merged, one) << size << " ranks";
    ASSERT_EQ(values.size(), 772u);
    EXPECT_EQ(values.back(), 776.0 * 776.0);
  }
}

TEST(BatchRun, CsvFieldsKeepEmptyFields) {
  EXPECT_EQ(csv_fields("1,,inf,"), (std::vector<std::string_view>{"1", "", "inf", ""}));
  EXPECT_EQ(csv_fields(""), (std::vector<std::string_view>{""}));
}

TEST(BatchEngine, AFailureOnAnotherRankStopsRankZero) {
  const ChunkEvaluator failing_on_rank_one = [](std::uint64_t first, std::uint64_t last, const std::function<bool()>& c) {
    if (first == 10) throw std::runtime_error("chunk 1 failed");  // chunk 1 of size 10: rank 1's
    return squares(first, last, c);
  };
  EngineOptions o;
  o.end = 100, o.chunk_size = 10;
  std::string delivered;
  EXPECT_THROW(on_ranks(2, [&](ChunkTransport& t) { run_ranks(failing_on_rank_one, o, &t, [&](Chunk&& c) { delivered += c.text; }); }),
               std::runtime_error);
  EXPECT_EQ(delivered, expected_rows(0, 10));  // only what precedes the failed chunk
}

// ---------------------------------------------------------------------------------------
// Monte Carlo as a library call

MonteCarloEvaluator mc_evaluator(std::uint64_t seed = 5) {
  MonteCarloSpec spec;
  spec.seed = seed;
  spec.w = Distribution::parse("uniform:-2:5", "--w-dist");
  spec.mu_eta = Distribution::parse("normal:3:1", "--mu-eta-dist");
  return MonteCarloEvaluator(paper_scenario(), spec);
}

MonteCarloRun mc_run(const MonteCarloEvaluator& ev, const std::string& out, unsigned threads, bool resume = false,
                     ChunkTransport* ranks = nullptr) {
  MonteCarloRunOptions o;
  o.samples = 1500;
  o.threads = threads;
  o.out = out;
  o.resume = resume;
  o.transport = ranks;
  return run_montecarlo(ev, o);
}

// on_chunk (the Python package keeps the rows in memory with it): every row in sample order,
// the file's bytes after its header, for any thread count.
TEST(BatchMonteCarlo, OnChunkHandsOverTheFileRowsInOrder) {
  const MonteCarloEvaluator ev = mc_evaluator();
  const TempFile file("mc-chunks");
  for (unsigned threads : {1u, 2u}) {
    MonteCarloRunOptions o;
    o.samples = 1500;
    o.threads = threads;
    o.out = file.path();
    std::string rows;
    std::uint64_t next = 0;
    o.on_chunk = [&](const Chunk& c) {
      EXPECT_EQ(c.first, next);
      next += c.count;
      rows += c.text;
    };
    ASSERT_TRUE(run_montecarlo(ev, o).complete);
    EXPECT_EQ(next, 1500u);
    EXPECT_EQ(ev.header() + rows, slurp(file.path()));
  }
}

TEST(BatchMonteCarlo, SameBytesForOneAndTwoThreadsAndOneToThreeRanks) {
  const MonteCarloEvaluator ev = mc_evaluator();
  const TempFile one("mc-1"), two("mc-2");
  const MonteCarloRun a = mc_run(ev, one.path(), 1);
  ASSERT_TRUE(a.complete);
  EXPECT_EQ(a.batch.computed, 1500u);
  EXPECT_EQ(a.summary.samples, 1500u);
  const std::string bytes = slurp(one.path());
  EXPECT_EQ(std::count(bytes.begin(), bytes.end(), '\n'), 1501);
  const MonteCarloRun b = mc_run(ev, two.path(), 2);
  EXPECT_EQ(slurp(two.path()), bytes);
  EXPECT_EQ(b.summary.stable, a.summary.stable);
  for (int size : {1, 2, 3}) {
    const TempFile ranked("mc-ranks-" + std::to_string(size));
    MonteCarloSummary summary;
    on_ranks(size, [&](ChunkTransport& t) {
      const MonteCarloRun r = mc_run(ev, ranked.path(), 1, false, &t);
      EXPECT_EQ(r.batch.root, t.rank() == 0);
      if (r.batch.root) summary = r.summary;
    });
    EXPECT_EQ(slurp(ranked.path()), bytes) << size << " ranks";
    EXPECT_EQ(summary.stable, a.summary.stable);
    EXPECT_EQ(summary.worst, a.summary.worst);
    EXPECT_EQ(summary.margin_q50, a.summary.margin_q50);
  }
}

TEST(BatchMonteCarlo, ResumeAfterATruncationGivesTheUninterruptedBytes) {
  const MonteCarloEvaluator ev = mc_evaluator();
  const TempFile full("mc-full"), cut("mc-cut");
  const MonteCarloRun reference = mc_run(ev, full.path(), 2);
  const std::string bytes = slurp(full.path());
  for (std::size_t at : {bytes.size() / 3, bytes.find('\n', bytes.size() / 2) + 1, std::size_t{10}}) {
    for (int size : {1, 2}) {
      std::ofstream(cut.path(), std::ios::binary) << bytes.substr(0, at);
      copy_digest(full.path(), cut.path());
      MonteCarloRun r;
      on_ranks(size, [&](ChunkTransport& t) {
        const MonteCarloRun mine = mc_run(ev, cut.path(), 2, true, &t);
        if (mine.batch.root) r = mine;
      });
      EXPECT_EQ(slurp(cut.path()), bytes) << "cut at " << at << ", " << size << " ranks";
      ASSERT_TRUE(r.complete);
      EXPECT_EQ(r.batch.rows(), 1500u);
      EXPECT_GT(r.batch.computed, 0u);
      EXPECT_EQ(r.summary.stable, reference.summary.stable);  // the resumed rows count too
      EXPECT_EQ(r.summary.worst, reference.summary.worst);
    }
  }
}

// A digit flipped in a middle row (neither the first nor the last, which are recomputed) is
// found through the digest file and named by its line; a file without a digest is refused.
TEST(BatchMonteCarlo, ResumeFindsAChangedRowAnywhereAndNamesItsLine) {
  const MonteCarloEvaluator ev = mc_evaluator();
  const TempFile file("mc-flip");
  mc_run(ev, file.path(), 1);
  std::string bytes = slurp(file.path());
  std::size_t at = 0;
  for (int line = 1; line < 700; ++line) at = bytes.find('\n', at) + 1;  // the start of line 700
  const std::size_t digit = bytes.find_first_of("123456789", bytes.find(',', at) + 1);
  bytes[digit] = bytes[digit] == '9' ? '8' : static_cast<char>(bytes[digit] + 1);
  std::ofstream(file.path(), std::ios::binary) << bytes.substr(0, bytes.size() - 10);  // cut: a resume
  try {
    mc_run(ev, file.path(), 1, true);
    FAIL() << "resumed a changed row";
  } catch (const UsageError& e) {
    EXPECT_NE(std::string(e.what()).find(file.path() + " line 700 was changed"), std::string::npos) << e.what();
  }
  std::filesystem::remove(digest_path(file.path()));
  EXPECT_THROW(mc_run(ev, file.path(), 1, true), UsageError);  // no digest: its rows cannot be checked
}

TEST(BatchMonteCarlo, ResumeRefusesAMismatchingHeaderOrOtherOptions) {
  const MonteCarloEvaluator ev = mc_evaluator();
  const TempFile file("mc-other");
  mc_run(ev, file.path(), 1);
  const std::string bytes = slurp(file.path());
  std::filesystem::resize_file(file.path(), bytes.size() / 2);
  MonteCarloSpec simulate = ev.spec();
  simulate.simulate = true;  // another header
  try {
    mc_run(MonteCarloEvaluator(paper_scenario(), simulate), file.path(), 1, true);
    ADD_FAILURE() << "resumed a file with another header";
  } catch (const UsageError& e) {
    EXPECT_NE(std::string(e.what()).find("has the header"), std::string::npos) << e.what();
  }
  EXPECT_THROW(mc_run(mc_evaluator(6), file.path(), 1, true), UsageError);  // another seed
  EXPECT_EQ(std::filesystem::file_size(file.path()), bytes.size() / 2) << "a refused file is left alone";
  EXPECT_THROW(mc_run(ev, "", 1, true), UsageError);  // nothing to resume
}

// ---------------------------------------------------------------------------------------
// Sweep as a library call

SweepEvaluator sweep_evaluator(const std::string& param, double from, double to, int count, bool simulate = false) {
  return SweepEvaluator(paper_scenario(), SweepSpec{param, from, to, count, simulate});
}

/// Runs the sweep into `out` on `size` fake ranks (none for 0) and returns rank 0's points.
std::vector<std::vector<double>> sweep_points(const SweepEvaluator& ev, const std::string& out, int size,
                                              unsigned threads = 1, bool resume = false) {
  std::vector<std::vector<double>> points;
  auto run = [&](ChunkTransport* t) {
    SweepRunOptions o;
    o.out = out, o.threads = threads, o.resume = resume, o.transport = t;
    o.on_point = [&](const SweepPoint& p) { points.push_back(ev.numbers(p)); };
    const SweepRun r = run_sweep(ev, o);
    if (r.batch.root) {
      EXPECT_TRUE(r.complete);
      EXPECT_EQ(r.stable_points, static_cast<std::uint64_t>(std::count_if(
                                     points.begin(), points.end(), [&](const auto& v) { return v[ev.model().size() + 2] == 1.0; })));
    }
  };
  if (size == 0) run(nullptr);
  else on_ranks(size, [&](ChunkTransport& t) { run(&t); });
  return points;
}

TEST(BatchMonteCarlo, TheSampleCountIsBounded) {
  EXPECT_THROW(check_sample_count(0), UsageError);
  EXPECT_THROW(check_sample_count(kMaxSamples + 1), UsageError);
  EXPECT_THROW(check_sample_count(~std::uint64_t{0}), UsageError);
  EXPECT_NO_THROW(check_sample_count(kMaxSamples));
}

TEST(BatchMonteCarlo, DistributionsWhoseDrawsOverflowAreRefused) {
  EXPECT_THROW(Distribution::parse("uniform:-1e308:1e308", "--w-dist"), UsageError);
  EXPECT_THROW(Distribution::parse("normal:0:1e308", "--w-dist"), UsageError);
  EXPECT_NO_THROW(Distribution::parse("uniform:-1e307:1e307", "--w-dist"));
  EXPECT_NO_THROW(Distribution::parse("normal:1e300:1e300", "--w-dist"));
}

// Two runs on one --out: the second stops at once (flock, per open file) and the first
// run's file is untouched by it.
TEST(BatchMonteCarlo, ASecondRunOnTheSameFileIsRefused) {
  const MonteCarloEvaluator ev = mc_evaluator();
  const TempFile file("mc-locked");
  AppendedFile holder(file.path(), AppendedFile::Mode::truncate);
  holder.append("held\n");
  try {
    mc_run(ev, file.path(), 1);
    FAIL() << "expected the second run to be refused";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()), file.path() + " is in use by another run");
  }
  EXPECT_EQ(slurp(file.path()), "held\n");
}

TEST(BatchSweep, RowsAreTheEvaluatorsAndTheSameForAnyThreadOrRankCount) {
  const SweepEvaluator ev = sweep_evaluator("mu_theta", 0.0, 2.0, 11);
  const TempFile one("sw-1");
  const auto points = sweep_points(ev, one.path(), 0);
  ASSERT_EQ(points.size(), 11u);
  const std::string bytes = slurp(one.path());
  std::string expected = ev.header();
  for (std::uint64_t k = 0; k < ev.points(); ++k) expected += ev.row(ev.evaluate(k));
  EXPECT_EQ(bytes, expected);
  EXPECT_EQ(bytes.rfind("value,abscissa_1,abscissa_2,abscissa_3,abscissa_4,network_abscissa,stable\n0,", 0), 0u);
  EXPECT_EQ(points[5][0], 1.0);  // mu_theta = 0 + 2 * 5 / 10
  const TempFile two("sw-2");
  EXPECT_EQ(sweep_points(ev, two.path(), 0, 2), points);
  EXPECT_EQ(slurp(two.path()), bytes);
  for (int size : {2, 3}) {
    const TempFile ranked("sw-ranks-" + std::to_string(size));
    EXPECT_EQ(sweep_points(ev, ranked.path(), size), points) << size << " ranks";
    EXPECT_EQ(slurp(ranked.path()), bytes) << size << " ranks";
  }
}

TEST(BatchSweep, SamplePeriodRowsDecodeToTheirPoints) {
  const SweepEvaluator ev = sweep_evaluator("T", 0.01, 0.04, 4);
  const SweepPoint p = ev.evaluate(2);
  ASSERT_TRUE(p.radii.has_value());
  EXPECT_EQ(ev.numbers(ev.point(ev.numbers(p))), ev.numbers(p));
  EXPECT_EQ(ev.numbers(p).size(), ev.columns());
  EXPECT_FALSE(p.stable);  // 0.03 s is beyond the largest stable period, 0.0291 s
}

TEST(BatchSweep, ResumeAfterATruncationGivesTheUninterruptedBytesAndPoints) {
  const SweepEvaluator ev = sweep_evaluator("w_3", -3.0, 6.0, 19);
  const TempFile full("sw-full"), cut("sw-cut");
  const auto points = sweep_points(ev, full.path(), 0);
  const std::string bytes = slurp(full.path());
  for (std::size_t at : {bytes.size() / 2, bytes.find('\n', bytes.size() / 3) + 1, std::size_t{20}, std::size_t{0}}) {
    for (int size : {0, 2}) {
      std::ofstream(cut.path(), std::ios::binary) << bytes.substr(0, at);
      copy_digest(full.path(), cut.path());
      EXPECT_EQ(sweep_points(ev, cut.path(), size, 1, true), points) << "cut at " << at;
      EXPECT_EQ(slurp(cut.path()), bytes) << "cut at " << at << ", " << size << " ranks";
    }
  }
}

TEST(BatchSweep, ResumeRefusesAMismatchingHeaderOrOtherValues) {
  const TempFile file("sw-other");
  sweep_points(sweep_evaluator("mu_theta", 0.0, 2.0, 11), file.path(), 0);
  const std::string bytes = slurp(file.path());
  std::filesystem::resize_file(file.path(), bytes.size() / 2);
  auto resume = [&](const SweepEvaluator& ev) { sweep_points(ev, file.path(), 0, 1, true); };
  try {
    resume(sweep_evaluator("T", 0.01, 0.02, 11));  // the radii columns: another header
    ADD_FAILURE() << "resumed a file with another header";
  } catch (const UsageError& e) {
    EXPECT_NE(std::string(e.what()).find("has the header"), std::string::npos) << e.what();
  }
  try {
    resume(sweep_evaluator("mu_theta", 0.0, 4.0, 11));  // same header, other values
    ADD_FAILURE() << "resumed a file with other values";
  } catch (const UsageError& e) {
    EXPECT_NE(std::string(e.what()).find("expected the value"), std::string::npos) << e.what();
  }
  EXPECT_THROW(resume(sweep_evaluator("w", 0.0, 2.0, 11)), UsageError);  // same values, other parameter
  EXPECT_EQ(std::filesystem::file_size(file.path()), bytes.size() / 2);
}

/// The first `rows` rows of a batch file as the release before the shortest formatter wrote
/// them (every finite number by %.17g: 0.20000000000000001 for 0.2), with their digest file.
void write_printf_spelled(const std::string& bytes, std::size_t rows, std::uint64_t rows_per_block,
                          const std::string& path) {
  std::istringstream in(bytes);
  std::string header, line, out;
  std::getline(in, header);
  for (std::size_t k = 0; k < rows && std::getline(in, line); ++k) {
    std::string row;
    for (const auto field : csv_fields(line)) {
      const std::string text(field);
      const double v = std::strtod(text.c_str(), nullptr);
      char spelled[40];
      std::snprintf(spelled, sizeof spelled, "%.17g", v);
      row += (row.empty() ? "" : ",") + (std::isfinite(v) ? std::string(spelled) : text);
    }
    out += row + "\n";
  }
  std::ofstream(path, std::ios::binary) << header << '\n' << out;
  DigestWriter digests(rows_per_block);
  std::ofstream(digest_path(path), std::ios::binary) << digests.header() << digests.add(out);
}

TEST(BatchSweep, ResumeTakesAFileWrittenWithPrintfDigits) {
  // mu_theta = 0, 0.2, 0.4, ...: %.17g wrote 0.20000000000000001 where format_exact writes 0.2;
  // the value check compares numbers, so the old file resumes and keeps its bytes.
  const SweepEvaluator ev = sweep_evaluator("mu_theta", 0.0, 2.0, 11);
  const TempFile full("sw-printf-full"), old("sw-printf-old");
  const auto points = sweep_points(ev, full.path(), 0);
  const std::string bytes = slurp(full.path());
  write_printf_spelled(bytes, 5, 1, old.path());
  const std::string old_bytes = slurp(old.path());
  ASSERT_NE(old_bytes.find("0.20000000000000001,"), std::string::npos) << old_bytes;
  EXPECT_EQ(sweep_points(ev, old.path(), 0, 1, true), points);
  const std::string resumed = slurp(old.path());
  EXPECT_EQ(resumed.substr(0, old_bytes.size()), old_bytes);
  // The rows computed after the resume are the uninterrupted run's rows, byte for byte.
  std::size_t at = 0;
  for (int line = 0; line < 6; ++line) at = bytes.find('\n', at) + 1;
  EXPECT_EQ(resumed.substr(old_bytes.size()), bytes.substr(at));
}

TEST(BatchMonteCarlo, ResumeTakesAFileWrittenWithPrintfDigits) {
  const MonteCarloEvaluator ev = mc_evaluator();
  const TempFile full("mc-printf-full"), old("mc-printf-old");
  const MonteCarloRun reference = mc_run(ev, full.path(), 1);
  write_printf_spelled(slurp(full.path()), 600, 256, old.path());
  ASSERT_NE(slurp(old.path()), slurp(full.path()).substr(0, slurp(old.path()).size()));  // respelled
  const MonteCarloRun r = mc_run(ev, old.path(), 1, true);
  ASSERT_TRUE(r.complete);
  EXPECT_EQ(r.batch.rows(), 1500u);
  EXPECT_EQ(r.summary.stable, reference.summary.stable);
  EXPECT_EQ(r.summary.worst, reference.summary.worst);
  EXPECT_EQ(r.summary.margin_q50, reference.summary.margin_q50);
}

TEST(BatchSweep, UsageErrorsComeFromTheEvaluator) {
  EXPECT_THROW(sweep_evaluator("w_9", 0, 1, 3), UsageError);
  EXPECT_THROW(sweep_evaluator("mu_theta", 0, 1, 0), UsageError);
  EXPECT_THROW(sweep_evaluator("T", 0, 0.02, 3), UsageError);
  EXPECT_THROW(sweep_evaluator("T", 0.01, 0.03, 3, true), UsageError);  // 0.02 does not divide dt = 0.05
}

}  // namespace
}  // namespace formpursuit
