#include "formpursuit/core/parallel.hpp"

#include <algorithm>
#include <atomic>
#include <exception>
#include <system_error>
#include <thread>
#include <vector>

namespace formpursuit {

unsigned worker_count(unsigned threads) {
  if (threads > 0) return threads;
  return std::max(1u, std::thread::hardware_concurrency());
}

WorkerThreads::WorkerThreads(unsigned count, const std::function<void()>& body) {
  threads_.reserve(count);
  try {
    for (unsigned t = 0; t < count; ++t) threads_.emplace_back(body);
  } catch (const std::system_error&) {
    // The system refused another thread: the started ones share all the work (see started()).
  }
}

void WorkerThreads::join() {
  for (auto& t : threads_)
    if (t.joinable()) t.join();
}

void run_workers(unsigned count, const std::function<void()>& body) {
  if (count <= 1) {
    body();
    return;
  }
  WorkerThreads pool(count, body);
  if (pool.started() == 0) body();
  pool.join();
}

void parallel_for_index(std::size_t n, unsigned threads, const std::function<void(std::size_t)>& body) {
  std::vector<std::exception_ptr> errors(n);
  // Indices are handed out in ascending order (one atomic counter) and no new ones after a
  // failure: every index below a failing one has then been taken and runs to its end, so the
  // scan after the join finds the failure of the smallest index, as a serial loop would.
  std::atomic<std::size_t> next{0};
  std::atomic<bool> failed{false};
  auto work = [&] {
    while (!failed.load(std::memory_order_relaxed)) {
      const std::size_t i = next.fetch_add(1);
      if (i >= n) break;
      try {
        body(i);
      } catch (...) {
        errors[i] = std::current_exception();
        failed.store(true, std::memory_order_relaxed);
      }
    }
  };
  run_workers(static_cast<unsigned>(std::min<std::size_t>(worker_count(threads), n)), work);
  for (const auto& e : errors)
    if (e) std::rethrow_exception(e);
}

}  // namespace formpursuit
