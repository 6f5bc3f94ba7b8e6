// The MPI face of the batch engine: under an MPI launcher, the ranks of MPI_COMM_WORLD as a
// ChunkTransport (formpursuit/batch/transport.hpp). The library never links MPI; only the
// executable does, when CMake found it (FORMPURSUIT_WITH_MPI).

#include <cstdlib>
#include <iostream>

#include "commands.hpp"
#include "formpursuit/core/errors.hpp"

#ifdef FORMPURSUIT_WITH_MPI
#include <mpi.h>
#endif

namespace formpursuit::cli {

#ifdef FORMPURSUIT_WITH_MPI
namespace {

/// True when an MPI launcher started us (mpirun and srun set one of these): only then is MPI
/// initialised, so a plain run neither pays for it nor needs a launcher.
bool launched_by_mpi() {
  for (const char* name : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMIX_RANK"})
    if (std::getenv(name)) return true;
  return false;
}

constexpr int kTextTag = 1, kHeadTag = 2, kValuesTag = 3;

/// MPI_COMM_WORLD for the lifetime of the object (MPI_Init_thread .. MPI_Finalize). Only the
/// main thread of each rank calls MPI (the engine's workers just compute): MPI_THREAD_FUNNELED.
class MpiTransport final : public ChunkTransport {
 public:
  MpiTransport() {
    int provided = 0;
    MPI_Init_thread(nullptr, nullptr, MPI_THREAD_FUNNELED, &provided);
    MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
    MPI_Comm_size(MPI_COMM_WORLD, &size_);
  }
  ~MpiTransport() override { MPI_Finalize(); }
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

/// Runs `body`; any exception on any rank aborts the whole job after the usual error line
/// (a blocked peer would otherwise wait forever): exit 2 for usage errors, else 1.
int aborting_on_error(MpiTransport& mpi, const std::function<int(ChunkTransport*)>& body) {
  try {
    return body(&mpi);
  } catch (const UsageError& e) {
    if (mpi.rank() == 0) std::cerr << "error: " << e.what() << std::endl;
    MPI_Abort(MPI_COMM_WORLD, 2);
  } catch (const std::exception& e) {
    std::cerr << "error: rank " << mpi.rank() << ": " << e.what() << std::endl;
    MPI_Abort(MPI_COMM_WORLD, 1);
  }
  return 1;
}

}  // namespace
#endif

int run_with_ranks(const std::function<int(ChunkTransport*)>& body) {
#ifdef FORMPURSUIT_WITH_MPI
  if (launched_by_mpi()) {
    MpiTransport mpi;
    if (mpi.size() > 1) return aborting_on_error(mpi, body);
  }
#endif
  return body(nullptr);
}

}  // namespace formpursuit::cli
