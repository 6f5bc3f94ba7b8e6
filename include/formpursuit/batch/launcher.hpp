#pragma once
/// @file
/// Launcher: the ranks of a distributed batch when an MPI launcher (mpirun, srun) started the
/// process. The library does not link MPI. The MPI transport is a separately built module,
/// libformpursuit_mpi.so (src/mpi/), placed next to the executable and next to the Python
/// module; it is loaded with dlopen only when a batch asks for its ranks in a process that a
/// launcher started, so `formpursuit --version`, `analyze`, `simulate`, or `import
/// formpursuit`, never map OpenMPI's libraries or pay its start-up (docs/performance.md).

#include <functional>

#include "formpursuit/batch/transport.hpp"

namespace formpursuit {

/// The launcher's ranks as a ChunkTransport, plus what a failing rank needs.
class LauncherTransport : public ChunkTransport {
 public:
  /// Ends every rank of the job with exit status `code` (MPI_Abort): after an error on one
  /// rank, a peer blocked in receive() would otherwise wait forever.
  [[noreturn]] virtual void abort(int code) = 0;
};

/// The module's C entry points (looked up by name with dlsym):
/// - `int formpursuit_mpi_abi(void)` returns kLauncherAbi of the headers it was built with
///   (a module of another build is refused, not called);
/// - `LauncherTransport* formpursuit_mpi_open(void)` initialises MPI (MPI_Init_thread,
///   MPI_THREAD_FUNNELED: only the thread that calls the engine talks to the other ranks) and
///   returns the transport over MPI_COMM_WORLD, owned by the caller; deleting it finalises MPI.
inline constexpr int kLauncherAbi = 1;
inline constexpr const char* kLauncherModule = "libformpursuit_mpi.so";

/// True when the process should use a launcher's ranks: FORMPURSUIT_MPI=0 in the environment
/// says never, FORMPURSUIT_MPI=1 always (the explicit option); otherwise when one of the
/// variables mpirun (OpenMPI), srun and PMI launchers set is present: OMPI_COMM_WORLD_SIZE,
/// PMI_SIZE, PMIX_RANK.
bool launched_by_mpi();

/// The process's launcher transport: loaded and created on the first call (MPI initialised
/// once per process; MPI_Finalize at exit), null when launched_by_mpi() is false. The module
/// is looked for at $FORMPURSUIT_MPI_MODULE if set, else next to the object that holds this
/// library (the executable, or the Python extension module) as libformpursuit_mpi.so, else
/// next to /proc/self/exe, else by the dynamic loader's own search.
/// @throws std::runtime_error "this process runs under an MPI launcher (VAR is set) but the
///         MPI module cannot be loaded: ...; set FORMPURSUIT_MPI=0 to run it as one process"
///         when the module is missing, of another build, or fails to start.
LauncherTransport* launcher_transport();

/// MPI_Finalize now (if the transport was created): later launcher_transport() calls throw.
/// Registered with std::atexit on creation; a face may call it earlier.
void close_launcher_transport();

/// Runs `body(transport)` with the launcher's ranks when there are more than one, else
/// `body(nullptr)`: one process. Under ranks, an exception on any rank ends the whole job
/// after one line on standard error: a UsageError is printed by rank 0 alone as
/// `error: <what>` and the job exits 2; any other exception as `error: rank R: <what>`, exit 1.
/// @throws what launcher_transport() throws; outside ranks, whatever `body` throws.
int run_with_ranks(const std::function<int(ChunkTransport*)>& body);

}  // namespace formpursuit
