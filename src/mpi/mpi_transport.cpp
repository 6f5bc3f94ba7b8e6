// libformpursuit_mpi.so: the MPI face of the batch engine, a module of its own that the library
// loads on demand (formpursuit/batch/launcher.hpp) when a launcher started the process. It is
// the only file that includes <mpi.h> and the only binary that links OpenMPI; it uses nothing of
// the library but the transport interface (headers only).

#include <mpi.h>

#include <cstdint>
#include <cstdlib>
#include <new>

#include "formpursuit/batch/launcher.hpp"

namespace formpursuit::mpi {
namespace {

constexpr int kTextTag = 1, kHeadTag = 2, kValuesTag = 3;

/// MPI_COMM_WORLD for the lifetime of the object (MPI_Init_thread .. MPI_Finalize). Only the
/// main thread of each rank calls MPI (the engine's workers just compute): MPI_THREAD_FUNNELED.
class MpiTransport final : public LauncherTransport {
 public:
  MpiTransport() {
    int provided = 0;
    MPI_Init_thread(nullptr, nullptr, MPI_THREAD_FUNNELED, &provided);
    MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
    MPI_Comm_size(MPI_COMM_WORLD, &size_);
  }
  ~MpiTransport() override {
    int finalized = 0;
    MPI_Finalized(&finalized);
    if (!finalized) MPI_Finalize();
  }
  MpiTransport(const MpiTransport&) = delete;
  MpiTransport& operator=(const MpiTransport&) = delete;

  int rank() const override { return rank_; }
  int size() const override { return size_; }

  /// Three messages: the rows, (first, count, complete), the values.
  void send(const Chunk& c) override {
    MPI_Send(c.text.data(), static_cast<int>(c.text.size()), MPI_CHAR, 0, kTextTag, MPI_COMM_WORLD);
    const std::uint64_t head[3] = {c.first, c.count, c.complete ? 1u : 0u};
    MPI_Send(head, 3, MPI_UINT64_T, 0, kHeadTag, MPI_COMM_WORLD);
    MPI_Send(c.values.data(), static_cast<int>(c.values.size()), MPI_DOUBLE, 0, kValuesTag, MPI_COMM_WORLD);
  }

  Chunk receive(int from) override {
    Chunk c;
    c.text.resize(incoming(from, kTextTag, MPI_CHAR));
    MPI_Recv(c.text.data(), static_cast<int>(c.text.size()), MPI_CHAR, from, kTextTag, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
    std::uint64_t head[3] = {0, 0, 0};
    MPI_Recv(head, 3, MPI_UINT64_T, from, kHeadTag, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
    c.first = head[0], c.count = head[1], c.complete = head[2] != 0;
    c.values.resize(incoming(from, kValuesTag, MPI_DOUBLE));
    MPI_Recv(c.values.data(), static_cast<int>(c.values.size()), MPI_DOUBLE, from, kValuesTag, MPI_COMM_WORLD,
             MPI_STATUS_IGNORE);
    return c;
  }

  std::int64_t broadcast(std::int64_t value) override {
    long long v = value;
    MPI_Bcast(&v, 1, MPI_LONG_LONG, 0, MPI_COMM_WORLD);
    return v;
  }

  [[noreturn]] void abort(int code) override {
    MPI_Abort(MPI_COMM_WORLD, code);
    std::_Exit(code);  // MPI_Abort does not return; if it did, still end this rank
  }

 private:
  /// The element count of the next message with `tag` from `from`.
  static std::size_t incoming(int from, int tag, MPI_Datatype type) {
    MPI_Status status;
    int count = 0;
    MPI_Probe(from, tag, MPI_COMM_WORLD, &status);
    MPI_Get_count(&status, type, &count);
    return static_cast<std::size_t>(count);
  }

  int rank_{0};
  int size_{1};
};

}  // namespace
}  // namespace formpursuit::mpi

extern "C" {

__attribute__((visibility("default"))) int formpursuit_mpi_abi() { return formpursuit::kLauncherAbi; }

__attribute__((visibility("default"))) formpursuit::LauncherTransport* formpursuit_mpi_open() {
  return new (std::nothrow) formpursuit::mpi::MpiTransport();
}

}
