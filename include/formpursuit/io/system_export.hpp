#pragma once
/// @file
/// System export (io): `simulate --export-system DIR` writes the run's closed loop x' = A x for
/// other tools (SciPy, Octave; studies/benchmarks/compare-peers): A.mtx (Matrix Market,
/// coordinate real general, 1-based), x0.txt, times.txt and, up to kExportReferenceLimit
/// states, reference.txt = expm(A t_k) x0, one row per output time; numbers round-trip exact (format_exact).

#include <Eigen/Dense>
#include <cstddef>
#include <filesystem>
#include <string>

#include "formpursuit/loop/closed_loop_system.hpp"
#include "formpursuit/model/scenario.hpp"
#include "formpursuit/run/simulation.hpp"

namespace formpursuit {

/// Systems up to this many states get DIR/reference.txt (the dense exact propagator).
inline constexpr Eigen::Index kExportReferenceLimit = 3000;

/// What export_system wrote.
struct ExportInfo {
  Eigen::Index dim{0};       ///< states of A
  Eigen::Index nonzeros{0};  ///< entries of A.mtx
  std::size_t outputs{0};    ///< rows of times.txt (and of reference.txt)
  bool reference{false};     ///< reference.txt written (dim <= kExportReferenceLimit)
};

/// DIR itself, made if absent.
/// @throws UsageError unless DIR is (or can be created as) a writable directory.
std::filesystem::path prepare_export_dir(const std::string& dir);

/// Writes the files of `system` (the loop the run integrated, not assembled again), each
/// atomically; a reference.txt of an earlier, smaller export is removed above the limit.
/// @throws std::runtime_error if a file cannot be written.
ExportInfo export_system(const Scenario& scenario, const ClosedLoopSystem& system, const SimulationOptions& options,
                         const std::filesystem::path& dir);

}  // namespace formpursuit
