#include "formpursuit/batch/engine.hpp"

#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <exception>
#include <map>
#include <mutex>
#include <optional>

#include "batch/allocator_tuning.hpp"
#include "formpursuit/core/parallel.hpp"

namespace formpursuit {
namespace {

/// The chunks of one rank's share, numbered by their position in it.
struct Share {
  std::uint64_t begin, end, size, stride, offset;
  std::uint64_t positions;  ///< chunks in this share

  explicit Share(const EngineOptions& o)
      : begin(o.begin), end(o.end), size(std::max<std::uint64_t>(o.chunk_size, 1)),
        stride(std::max<std::uint64_t>(o.stride, 1)), offset(o.offset) {
    // Rounded up without `n + size - 1`, which wraps near 2^64 and made a batch of
    // 2^64 - 1 items look empty (the run then ended "interrupted" after 0 items).
    const std::uint64_t n = end > begin ? end - begin : 0;
    const std::uint64_t total = n / size + (n % size != 0);
    positions = offset < total ? (total - offset) / stride + ((total - offset) % stride != 0) : 0;
  }
  std::uint64_t first(std::uint64_t pos) const { return begin + (offset + pos * stride) * size; }
  std::uint64_t last(std::uint64_t pos) const { return first(pos) + std::min(size, end - first(pos)); }
};

/// A finished chunk or the failure of its evaluation.
struct Slot {
  Chunk chunk;
  std::exception_ptr error;
};

/// The shared state of a threaded run: workers claim positions in ascending order and park
/// their results in a bounded reorder buffer; the calling thread takes them out in order.
class ReorderBuffer {
 public:
  ReorderBuffer(const ChunkEvaluator& evaluate, const EngineOptions& o, const Share& share, unsigned workers)
      : evaluate_(evaluate), options_(o), share_(share), window_(4ULL * workers + 4), running_(workers) {}

  /// A worker's life: claim, evaluate, park, until nothing is left to claim.
  void work() {
    while (const auto pos = claim()) {
      Slot slot;
      try {
        slot.chunk = evaluate_(share_.first(*pos), share_.last(*pos), options_.cancelled);
      } catch (...) {
        slot.error = std::current_exception();
      }
      std::lock_guard lock(mutex_);
      if (slot.error) stop_ = true;  // no new claims; the ones below this position finish
      ready_.emplace(*pos, std::move(slot));
      changed_.notify_all();
    }
    std::lock_guard lock(mutex_);
    --running_;
    changed_.notify_all();
  }

  /// For workers that never started: they will claim nothing.
  void not_started(unsigned count) {
    std::lock_guard lock(mutex_);
    running_ -= count;
  }

  /// The calling thread's loop: delivers the parked chunks in position order.
  std::uint64_t deliver(const std::function<void(Chunk&&)>& sink) {
    std::uint64_t delivered = 0;
    std::unique_lock lock(mutex_);
    while (next_write_ < share_.positions) {
      changed_.wait_for(lock, std::chrono::milliseconds(100),
                        [&] { return ready_.count(next_write_) > 0 || running_ == 0; });
      const auto it = ready_.find(next_write_);
      if (it == ready_.end()) {
        if (running_ == 0) break;  // cancelled: nothing more will come
        lock.unlock();
        if (options_.tick) options_.tick(delivered);
        lock.lock();
        continue;
      }
      Slot slot = std::move(it->second);
      ready_.erase(it);
      if (slot.error) std::rethrow_exception(slot.error);
      lock.unlock();
      const bool complete = slot.chunk.complete;
      delivered += slot.chunk.count;
      sink(std::move(slot.chunk));
      if (options_.tick) options_.tick(delivered);
      lock.lock();
      if (!complete) break;
      ++next_write_;
      changed_.notify_all();
    }
    return delivered;
  }

  /// Tells the workers to stop claiming (the end of the run, or the caller failed).
  void stop() {
    std::lock_guard lock(mutex_);
    stop_ = true;
    changed_.notify_all();
  }

 private:
  std::optional<std::uint64_t> claim() {
    std::unique_lock lock(mutex_);
    changed_.wait(lock, [&] { return stop_ || next_claim_ >= share_.positions || next_claim_ < next_write_ + window_; });
    if (stop_ || next_claim_ >= share_.positions || (options_.cancelled && options_.cancelled())) return std::nullopt;
    return next_claim_++;
  }

  const ChunkEvaluator& evaluate_;
  const EngineOptions& options_;
  const Share& share_;
  const std::uint64_t window_;  // how far workers may run ahead: bounds the buffer for uneven chunks
  std::mutex mutex_;
  std::condition_variable changed_;
  std::map<std::uint64_t, Slot> ready_;
  std::uint64_t next_claim_{0};
  std::uint64_t next_write_{0};
  unsigned running_;
  bool stop_{false};
};

/// No worker thread could start: the calling thread evaluates and delivers chunk by chunk.
std::uint64_t run_on_caller(const ChunkEvaluator& evaluate, const EngineOptions& o, const Share& share,
                            const std::function<void(Chunk&&)>& sink) {
  std::uint64_t delivered = 0;
  for (std::uint64_t pos = 0; pos < share.positions; ++pos) {
    if (o.cancelled && o.cancelled()) break;
    Chunk c = evaluate(share.first(pos), share.last(pos), o.cancelled);
    const bool complete = c.complete;
    delivered += c.count;
    sink(std::move(c));
    if (o.tick) o.tick(delivered);
    if (!complete) break;
  }
  return delivered;
}

}  // namespace

std::uint64_t run_chunks(const ChunkEvaluator& evaluate, const EngineOptions& o, const std::function<void(Chunk&&)>& sink) {
  const Share share(o);
  if (share.positions == 0) return 0;
  keep_freed_memory_for_batches();  // per-sample matrices reused, not returned to the kernel
  const unsigned threads = std::max(1u, o.threads);
  ReorderBuffer buffer(evaluate, o, share, threads);
  WorkerThreads pool(threads, [&buffer] { buffer.work(); });
  buffer.not_started(threads - pool.started());
  if (pool.started() == 0) return run_on_caller(evaluate, o, share, sink);
  std::uint64_t delivered = 0;
  try {
    delivered = buffer.deliver(sink);
  } catch (...) {
    buffer.stop();
    pool.join();
    throw;
  }
  buffer.stop();
  pool.join();
  return delivered;
}

std::uint64_t run_ranks(const ChunkEvaluator& evaluate, const EngineOptions& options, ChunkTransport* transport,
                        const std::function<void(Chunk&&)>& sink) {
  if (!transport || transport->size() <= 1) return run_chunks(evaluate, options, sink);
  EngineOptions mine = options;
  mine.stride = static_cast<std::uint64_t>(transport->size());
  mine.offset = static_cast<std::uint64_t>(transport->rank());
  mine.cancelled = {};
  mine.tick = {};
  if (transport->rank() != 0) {
    run_chunks(evaluate, mine, [transport](Chunk&& c) { transport->send(c); });
    return 0;
  }
  // Rank 0's own chunks arrive in its sink in order; before each one, the chunks of the other
  // ranks that precede it are received, so the merged sequence is the global order.
  EngineOptions whole = options;
  whole.stride = 1;
  whole.offset = 0;
  const Share all(whole);  // every chunk of the batch
  std::uint64_t next = 0, delivered = 0;
  auto deliver = [&](Chunk&& c) {
    delivered += c.count;
    sink(std::move(c));
    if (options.tick) options.tick(delivered);
    ++next;
  };
  auto receive_until = [&](std::uint64_t j) {
    while (next < j) deliver(transport->receive(static_cast<int>(next % mine.stride)));
  };
  run_chunks(evaluate, mine, [&](Chunk&& c) {
    receive_until((c.first - all.begin) / all.size);
    deliver(std::move(c));
  });
  receive_until(all.positions);
  return delivered;
}

}  // namespace formpursuit
