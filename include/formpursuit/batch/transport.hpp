#pragma once
/// @file
/// Transport: what the batch engine needs from a message layer to split a batch across ranks
/// (processes). The library does not link MPI: the module libformpursuit_mpi.so implements this
/// interface with MPI (src/mpi/mpi_transport.cpp, loaded on demand: launcher.hpp), the tests
/// with in-process queues. The partition, ordering
/// and merging logic is the engine's (engine.hpp), the same for every transport.

#include <cstdint>
#include <string>
#include <vector>

namespace formpursuit {

/// A run of consecutive items [first, first + count) of a batch, as the engine delivers it.
struct Chunk {
  std::uint64_t first{0};
  std::uint64_t count{0};     ///< items in it (fewer than asked when a cancelled item cut it short)
  std::string text;           ///< their output rows (CSV, with newlines), in item order
  std::vector<double> values; ///< the job's numbers per item (what its summary needs), item after item
  bool complete{true};        ///< false if a cancelled item cut it short: nothing may follow it
};

/// Point-to-point messages between the ranks 0 .. size() - 1 of one batch. Rank r computes
/// the chunks j with j mod size() = r and sends them, in ascending j, to rank 0, which merges
/// every rank's chunks in global order. Only the thread that calls the engine uses it.
class ChunkTransport {
 public:
  virtual ~ChunkTransport() = default;
  virtual int rank() const = 0;
  virtual int size() const = 0;
  /// On a rank other than 0: hands a finished chunk to rank 0 (may return before it arrives).
  virtual void send(const Chunk& chunk) = 0;
  /// On rank 0: the next chunk rank `from` sent (blocks until it arrives). Chunks of one rank
  /// arrive in the order they were sent.
  virtual Chunk receive(int from) = 0;
  /// Collective, every rank: returns rank 0's `value` on every rank (where the run starts
  /// after a resume, or that rank 0 failed to prepare it).
  virtual std::int64_t broadcast(std::int64_t value) = 0;
};

}  // namespace formpursuit
