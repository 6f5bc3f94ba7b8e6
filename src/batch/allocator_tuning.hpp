#pragma once
/// @file
/// The allocator setting of batch runs (private to the batch layer).

namespace formpursuit {

/// Tells glibc's malloc, once per process, to keep freed memory for reuse instead of returning
/// it to the kernel: M_TRIM_THRESHOLD 64 MiB (the free top of a heap is trimmed only beyond
/// it; the default 128 KiB trims after nearly every simulated sample) and M_MMAP_THRESHOLD
/// 32 MiB (blocks below it come from the heap, not from a fresh mmap each time: the default
/// threshold adapts upwards only after a free). A batch of simulated samples allocates and frees
/// the same per-sample matrices thousands of times; with the defaults about 15 % of its time
/// was page faults, madvise and TLB shootdowns (docs/performance.md section 11). The setting
/// is process-wide and stays (a later batch gains from it too); the memory a process keeps is
/// bounded by its largest sample's working set plus 64 MiB per malloc arena. Does nothing
/// on other C libraries.
void keep_freed_memory_for_batches();

}  // namespace formpursuit
