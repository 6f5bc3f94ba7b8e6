#pragma once
/// @file
/// Parallel: the one home of the library's threads (a `threads` option means the same
/// everywhere: 0 = every core).

#include <cstddef>
#include <functional>

namespace formpursuit {

/// The worker count for a `threads` option: threads itself when > 0, otherwise
/// std::thread::hardware_concurrency() (at least 1).
unsigned worker_count(unsigned threads);

/// Runs body(i) for i = 0 .. n-1 on min(worker_count(threads), n) std::threads
/// (the caller's thread when that is 1). Indices are taken in ascending order; after an
/// exception no new index is started, the workers are joined and the exception of the
/// smallest index is rethrown, so the caller sees the failure a serial loop would report.
/// body must write only to per-index storage.
void parallel_for_index(std::size_t n, unsigned threads, const std::function<void(std::size_t)>& body);

}  // namespace formpursuit
