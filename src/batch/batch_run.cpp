#include "formpursuit/batch/batch_run.hpp"

#include "formpursuit/core/format.hpp"

#include <filesystem>
#include <fstream>
#include <optional>

#include "formpursuit/core/errors.hpp"
#include "formpursuit/core/output_file.hpp"

namespace formpursuit {
namespace {

/// The file of a run on rank 0 and the rows it already holds.
struct OpenedOutput {
  ResumedRows resumed;
  std::optional<AppendedFile> file;
};

/// --resume: the rows already in the file, checked (the parser, the row count, and the first
/// and last row recomputed byte for byte, which catches options the header does not show),
/// the partial last line cut off.
ResumedRows prepare_resume(const BatchJob& job, const std::string& path) {
  ResumedRows e = read_resumed_rows(path, job.header, job.parse_row);
  if (e.rows > job.items)
    throw UsageError("--resume: " + path + " already has " + std::to_string(e.rows) + " rows, more than " +
                     job.count_option + " " + std::to_string(job.items));
  auto check = [&](std::uint64_t k, const std::string& text) {
    if (job.evaluate(k, k + 1, {}).text != text)
      throw UsageError("--resume: row " + std::to_string(k) + " of " + path + " differs from what " + job.row_source +
                       " give; rerun without --resume to start over");
  };
  if (e.rows > 0 && job.verify_resumed_ends) {
    check(0, e.first_row);
    check(e.rows - 1, e.last_row);
  }
  if (e.exists) std::filesystem::resize_file(path, e.valid_bytes);
  return e;
}

OpenedOutput open_output(const BatchJob& job, const BatchOptions& o) {
  OpenedOutput out;
  if (o.resume) out.resumed = prepare_resume(job, o.out);
  if (!o.out.empty()) {
    const bool append = o.resume && out.resumed.valid_bytes > 0;
    out.file.emplace(o.out, append ? AppendedFile::Mode::append : AppendedFile::Mode::truncate);
    if (!append) out.file->append(job.header);
  }
  return out;
}

}  // namespace

std::vector<std::string_view> csv_fields(std::string_view row) { return split_text(row, ','); }

void require_resume_target(bool resume, const std::string& out) {
  if (resume && out.empty()) throw UsageError("--resume needs --out FILE (the file to complete)");
}

ResumedRows read_resumed_rows(const std::string& path, const std::string& header, const RowParser& parse_row) {
  ResumedRows e;
  std::ifstream in(path, std::ios::binary);
  if (!in) return e;
  e.exists = true;
  const std::string expected = header.substr(0, header.size() - (header.ends_with('\n') ? 1 : 0));
  std::string line;
  std::uintmax_t offset = 0;
  bool have_header = false;
  for (std::uint64_t line_no = 1; std::getline(in, line); ++line_no) {
    if (in.eof()) break;  // no newline after it: a partial line, dropped
    const std::uintmax_t next = offset + line.size() + 1;
    if (!have_header) {
      if (line != expected)
        throw UsageError("--resume: " + path + " has the header '" + line.substr(0, 200) + "', expected '" + expected +
                         "' (another scenario or other options); rerun without --resume to start over");
      have_header = true;
      e.valid_bytes = offset = next;
      continue;
    }
    const std::string why = parse_row(e.rows, line, e.values);
    if (!why.empty()) throw UsageError("--resume: " + path + " line " + std::to_string(line_no) + ": " + why);
    if (e.rows == 0) e.first_row = line + "\n";
    e.last_row = line + "\n";
    ++e.rows;
    e.valid_bytes = offset = next;
  }
  return e;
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
    if (out.file) out.file->append(c.text);
    sink(c);
  });
  return result;
}

}  // namespace formpursuit
