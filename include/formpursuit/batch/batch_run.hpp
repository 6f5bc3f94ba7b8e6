#pragma once
/// @file
/// Batch run: a batch job written to an output file, the part `sweep` and `montecarlo` share
/// around the engine: the header, the rows appended and flushed as chunks finish (so that an
/// interrupted run leaves complete rows), `--resume` of such a file (checked, then completed
/// without repeating or losing a row), and the ranks of a transport (rank 0 alone touches the
/// file and tells the others where the run starts).

#include <cstdint>
#include <functional>
#include <string>
#include <string_view>
#include <vector>

#include "formpursuit/batch/engine.hpp"
#include "formpursuit/batch/resume_file.hpp"

namespace formpursuit {

/// What the batch computes and how its file looks.
struct BatchJob {
  std::uint64_t items{0};
  std::uint64_t chunk_size{1};
  std::string header;  ///< the file's first line, with the newline
  ChunkEvaluator evaluate;
  RowParser parse_row;
  /// --resume recomputes the first and the last complete row and compares them byte for byte
  /// (catches other options that keep the header); off where an item is too slow to redo.
  bool verify_resumed_ends{true};
  std::string count_option;  ///< the option giving `items`, for messages ("--samples")
  std::string row_source;    ///< what the rows depend on, for messages ("this seed and these distributions")
};

struct BatchOptions {
  unsigned threads{1};  ///< worker threads per rank (at least 1)
  std::string out;      ///< the output file; empty: none (rows are only handed to the sink)
  bool resume{false};   ///< complete `out` instead of starting over
  std::function<bool()> cancelled;  ///< see EngineOptions (ignored for a distributed run)
  /// Progress on rank 0: items delivered by this run and items this run has to compute.
  std::function<void(std::uint64_t done, std::uint64_t todo)> progress;
  ChunkTransport* transport{nullptr};  ///< null: one process
  /// Called on rank 0 once the output is open and resumed rows are checked, before any row
  /// reaches the sink: where a report prints its preamble (errors come before it).
  std::function<void()> on_start;
};

struct BatchResult {
  bool root{true};            ///< rank 0 (or a single process): the sink saw every row
  std::uint64_t resumed{0};   ///< rows taken from the resumed file
  std::uint64_t computed{0};  ///< rows computed and delivered by this run
  std::uint64_t rows() const { return resumed + computed; }
};

/// @throws UsageError "--resume needs --out FILE (the file to complete)" when resume is asked
///         without an output file.
void require_resume_target(bool resume, const std::string& out);

/// Runs `job` over items [0, job.items): opens `options.out` (fresh: the header; --resume:
/// checks the file with read_resumed_rows, refuses more rows than items and, if
/// verify_resumed_ends, a first or last row other than this job's, cuts a partial last line
/// and appends), then hands the resumed rows (one chunk without text) and every computed chunk
/// in item order to `sink`, after appending each chunk's text to the file. Every rank calls it;
/// only rank 0 opens the file, calls `sink`, `on_start` and `progress`.
/// @throws UsageError for a file --resume refuses; std::runtime_error if the file cannot be
///         written; whatever the evaluator or the sink throws (the file then holds every row
///         before the failing chunk).
BatchResult run_batch(const BatchJob& job, const BatchOptions& options, const std::function<void(const Chunk&)>& sink);

}  // namespace formpursuit
