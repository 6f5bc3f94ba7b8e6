#pragma once
/// @file
/// Parallel: the one home of the library's threads (a `threads` option means the same
/// everywhere: 0 = every core) and of the one rule for a thread the system refuses to start.

#include <cstddef>
#include <functional>
#include <thread>
#include <vector>

namespace formpursuit {

/// The worker count for a `threads` option: threads itself when > 0, otherwise
/// std::thread::hardware_concurrency() (at least 1).
unsigned worker_count(unsigned threads);

/// `count` std::threads each running `body` until it returns; joined by join() or the
/// destructor. The failed-start rule: a thread the system refuses (std::system_error) is not
/// retried and the ones started so far keep running, so the workers must take their work from
/// a shared queue (then the started ones do all of it); started() == 0 means none could start
/// and the caller must do the work on its own thread (run_workers does exactly that).
class WorkerThreads {
 public:
  /// @throws nothing for a refused thread (see started()); whatever copying `body` throws.
  WorkerThreads(unsigned count, const std::function<void()>& body);
  ~WorkerThreads() { join(); }
  WorkerThreads(const WorkerThreads&) = delete;
  WorkerThreads& operator=(const WorkerThreads&) = delete;

  unsigned started() const { return static_cast<unsigned>(threads_.size()); }
  /// Waits for every started thread (idempotent).
  void join();

 private:
  std::vector<std::thread> threads_;
};

/// Runs `body` on `count` threads and waits for them; with count <= 1, or when no thread
/// could start, runs it once on the calling thread instead (the failed-start rule of
/// WorkerThreads). `body` must share its work through a common queue.
void run_workers(unsigned count, const std::function<void()>& body);

/// Runs body(i) for i = 0 .. n-1 on min(worker_count(threads), n) std::threads
/// (the caller's thread when that is 1). Indices are taken in ascending order; after an
/// exception no new index is started, the workers are joined and the exception of the
/// smallest index is rethrown, so the caller sees the failure a serial loop would report.
/// body must write only to per-index storage.
void parallel_for_index(std::size_t n, unsigned threads, const std::function<void(std::size_t)>& body);

}  // namespace formpursuit
