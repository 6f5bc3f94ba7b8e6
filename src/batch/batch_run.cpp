#include "formpursuit/batch/batch_run.hpp"

#include "formpursuit/core/format.hpp"

#include <algorithm>
#include <bit>
#include <cstdint>
#include <optional>
#include <string_view>

#include "formpursuit/core/errors.hpp"
#include "formpursuit/core/output_file.hpp"

namespace formpursuit {
namespace {

/// The file of a run on rank 0, the rows it already holds and its digest file.
struct OpenedOutput {
  ResumedRows resumed;
  std::optional<AppendedFile> file;
  std::optional<AppendedFile> digest_file;
  std::optional<DigestWriter> digests;

  /// Appends rows to the file and their block digests to the digest file.
  void append(const std::string& rows) {
    if (!file) return;
    file->append(rows);
    if (digest_file) digest_file->append(digests->add(rows));
  }
};

std::uint64_t rows_per_block(const BatchJob& job) { return std::max<std::uint64_t>(job.chunk_size, 1); }

/// Two rows with the same fields, a field either the same text or, in both rows, a decimal
/// number (parse_decimal's strict grammar) with the same bits: a row written by a release that
/// spelled its numbers with %.17g's digits (0.20000000000000001) equals the recomputed row (0.2).
bool same_row(std::string_view a, std::string_view b) {
  auto trim = [](std::string_view r) { return r.empty() || r.back() != '\n' ? r : r.substr(0, r.size() - 1); };
  const auto fa = csv_fields(trim(a)), fb = csv_fields(trim(b));
  if (fa.size() != fb.size()) return false;
  for (std::size_t k = 0; k < fa.size(); ++k) {
    if (fa[k] == fb[k]) continue;
    const auto x = parse_decimal(fa[k], true), y = parse_decimal(fb[k], true);
    if (!x || !y || std::bit_cast<std::uint64_t>(*x) != std::bit_cast<std::uint64_t>(*y)) return false;
  }
  return true;
}

/// The message for a block whose rows do not match their digest: the first changed line,
/// found by recomputing that block (at most one chunk) when it holds more than one row.
std::string changed_block_message(const BatchJob& job, const std::string& path, const ResumedRows& e) {
  const std::uint64_t size = rows_per_block(job), first = *e.mismatched_block * size;
  const std::string_view held = e.mismatched_rows;
  const std::string again = size > 1 && first < job.items
                                ? job.evaluate(first, std::min(first + size, job.items), {}).text
                                : std::string();
  std::size_t at = 0;
  std::uint64_t row = first;
  if (size > 1) {
    while (at < held.size() && at < again.size()) {
      const std::size_t end = held.find('\n', at);
      if (held.substr(at, end - at + 1) != std::string_view(again).substr(at, end - at + 1)) break;
      at = end + 1;
      ++row;
    }
    if (at >= held.size())
      return "--resume: " + digest_path(path) + " does not match lines " + std::to_string(first + 2) + "-" +
             std::to_string(first + size + 1) + " of " + path + " (the digest file was changed); rerun without --resume to start over";
  }
  return "--resume: " + path + " line " + std::to_string(row + 2) +
         " was changed after it was written (it does not match " + digest_path(path) +
         "); rerun without --resume to start over";
}

/// --resume: the rows already in the file, checked (the parser, the row count, and the first
/// and last row recomputed, every number bit for bit (same_row), which catches options the
/// header does not show),
/// the partial last line left for the caller to cut off.
ResumedRows prepare_resume(const BatchJob& job, const std::string& path) {
  const std::optional<RowDigests> digests = read_row_digests(path);
  // Other blocks come from other options: read without them, so a header that shows those
  // options is the error named (it is the clearer one).
  const bool usable = digests && digests->rows_per_block == rows_per_block(job);
  ResumedRows e = read_resumed_rows(path, job.header, job.parse_row, usable ? &*digests : nullptr);
  if (digests && !usable && e.rows > 0)
    throw UsageError("--resume: " + digest_path(path) + " has blocks of " + std::to_string(digests->rows_per_block) +
                     " rows, this run writes " + std::to_string(rows_per_block(job)) +
                     " (other options); rerun without --resume to start over");
  if (!digests && e.rows > 0)
    throw UsageError("--resume: " + path + " has no digest file " + digest_path(path) +
                     " (written by an older release, or removed), so its rows cannot be checked; rerun without "
                     "--resume to start over");
  if (e.mismatched_block) throw UsageError(changed_block_message(job, path, e));
  if (e.rows > job.items)
    throw UsageError("--resume: " + path + " already has " + std::to_string(e.rows) + " rows, more than " +
                     job.count_option + " " + std::to_string(job.items));
  auto check = [&](std::uint64_t k, const std::string& text) {
    if (!same_row(job.evaluate(k, k + 1, {}).text, text))
      throw UsageError("--resume: row " + std::to_string(k) + " of " + path + " differs from what " + job.row_source +
                       " give; rerun without --resume to start over");
  };
  if (e.rows > 0 && job.verify_resumed_ends) {
    check(0, e.first_row);
    check(e.rows - 1, e.last_row);
  }
  return e;
}

/// Opens (and so locks) the file before anything reads or cuts it, so that a second run on
/// the same file stops at once and never truncates or checks rows another run is writing.
OpenedOutput open_output(const BatchJob& job, const BatchOptions& o) {
  OpenedOutput out;
  if (o.out.empty()) return out;
  out.file.emplace(o.out, AppendedFile::Mode::append);
  if (o.resume) out.resumed = prepare_resume(job, o.out);
  const bool append = o.resume && out.resumed.valid_bytes > 0;
  out.file->truncate(append ? out.resumed.valid_bytes : 0);
  if (!append) out.file->append(job.header);
  if (!out.file->regular()) return out;  // a device or a FIFO cannot be resumed: no digests
  out.digests.emplace(rows_per_block(job));
  out.digest_file.emplace(digest_path(o.out), AppendedFile::Mode::append);
  const std::string digest_header = out.digests->header();
  // Resumed rows are whole verified blocks (read_resumed_rows cuts the rest), so the digest
  // file keeps its header and exactly their digests: 16 hex digits and a newline each.
  const std::uint64_t kept_blocks = append ? out.resumed.rows / rows_per_block(job) : 0;
  out.digest_file->truncate(kept_blocks ? digest_header.size() + 17 * kept_blocks : 0);
  if (!kept_blocks) out.digest_file->append(digest_header);
  return out;
}

}  // namespace

void require_resume_target(bool resume, const std::string& out) {
  if (resume && out.empty()) throw UsageError("--resume needs --out FILE (the file to complete)");
}

BatchResult run_batch(const BatchJob& job, const BatchOptions& o, const std::function<void(const Chunk&)>& sink) {
  require_resume_target(o.resume, o.out);
  ChunkTransport* const transport = o.transport && o.transport->size() > 1 ? o.transport : nullptr;
  BatchResult result;
  result.root = !transport || transport->rank() == 0;
  OpenedOutput out;
  std::int64_t begin = 0;  // rank 0 decides (resume) and tells the others; < 0: rank 0 failed
  std::exception_ptr failure;
  if (result.root) {
    try {
      out = open_output(job, o);
      begin = static_cast<std::int64_t>(out.resumed.rows);
    } catch (...) {
      if (!transport) throw;
      failure = std::current_exception();
      begin = -1;
    }
  }
  if (transport) begin = transport->broadcast(begin);
  if (failure) std::rethrow_exception(failure);
  if (begin < 0) return result;  // rank 0 reports the error
  if (result.root) {
    if (o.on_start) o.on_start();
    result.resumed = out.resumed.rows;
    if (result.resumed > 0) sink(Chunk{0, result.resumed, {}, std::move(out.resumed.values), true});
  }
  EngineOptions e;
  e.begin = static_cast<std::uint64_t>(begin);
  e.end = job.items;
  e.threads = o.threads;
  e.chunk_size = job.chunk_size;
  e.cancelled = o.cancelled;
  if (o.progress) e.tick = [&o, todo = e.end - e.begin](std::uint64_t done) { o.progress(done, todo); };
  result.computed = run_ranks(job.evaluate, e, transport, [&](Chunk&& c) {
    out.append(c.text);
    sink(c);
  });
  return result;
}

}  // namespace formpursuit
