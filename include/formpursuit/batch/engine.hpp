#pragma once
/// @file
/// Engine: the one batch engine of `sweep` and `montecarlo`. Items 0 .. N-1 are cut into
/// chunks of consecutive items; worker threads (core/parallel.hpp) evaluate chunks in any
/// order and the calling thread receives them in ascending order through a bounded reorder
/// buffer; across ranks (transport.hpp) rank r evaluates every chunk j with j mod P = r and
/// rank 0 merges them in global order. The delivered sequence, and so every output byte, is
/// the same for any thread count and any rank count.

#include <cstdint>
#include <functional>

#include "formpursuit/batch/transport.hpp"

namespace formpursuit {

/// Evaluates items [first, last) into one chunk. It may stop early, with complete = false,
/// when `cancelled` interrupted an item (the items before it are kept). Called concurrently
/// from several threads: it must only read shared state.
using ChunkEvaluator =
    std::function<Chunk(std::uint64_t first, std::uint64_t last, const std::function<bool()>& cancelled)>;

struct EngineOptions {
  std::uint64_t begin{0};  ///< the first item of this run (items before it exist already)
  std::uint64_t end{0};    ///< one past the last item
  unsigned threads{1};     ///< worker threads (at least 1)
  std::uint64_t chunk_size{256};
  /// Only chunks j (of [begin, end) cut into chunk_size pieces) with j % stride == offset:
  /// one rank's share.
  std::uint64_t stride{1};
  std::uint64_t offset{0};
  /// Polled before a chunk is started; true stops the run: no new chunk starts, the chunks
  /// already started are finished (so the delivered rows stay a gap-free prefix). It is also
  /// handed to the evaluator, which may cut its chunk short (that chunk is the last delivered).
  std::function<bool()> cancelled;
  /// Called on the calling thread about ten times a second and after every chunk, with the
  /// number of items delivered so far (progress display).
  std::function<void(std::uint64_t done)> tick;
};

/// Evaluates the selected chunks on `threads` workers and hands them to `sink` in ascending
/// order, on the calling thread; workers run at most 4 threads + 4 chunks ahead of the sink.
/// If no worker thread can start, the calling thread evaluates the chunks itself. Returns the
/// number of items delivered; stops after the first incomplete chunk.
/// @throws the exception of the first (lowest) chunk whose evaluation failed, after every
///         chunk before it was delivered (as a serial loop would), or the sink's exception.
std::uint64_t run_chunks(const ChunkEvaluator& evaluate, const EngineOptions& options,
                         const std::function<void(Chunk&&)>& sink);

/// The same over the ranks of `transport` (every rank calls it with the same options; a null
/// transport or one of size 1 is run_chunks): rank r evaluates its share on its threads and
/// sends it to rank 0; rank 0 hands every rank's chunks to `sink` in global order, so its
/// sink sees exactly what one process's would. Ranks other than 0 never call `sink` and
/// `tick`. A distributed run is not cancelled (`cancelled` is ignored: under a launcher the
/// launcher owns Ctrl-C). Returns the items delivered to the sink (0 on other ranks).
/// @throws as run_chunks, and whatever the transport throws.
std::uint64_t run_ranks(const ChunkEvaluator& evaluate, const EngineOptions& options, ChunkTransport* transport,
                        const std::function<void(Chunk&&)>& sink);

}  // namespace formpursuit
