#pragma once
/// @file
/// Reading a batch file to resume: the header and the complete rows of an existing `sweep` or
/// `montecarlo` CSV, each row checked by the job's parser. Kept apart from the run itself so
/// that it depends on nothing but core (the resume fuzzer compiles only this and core/format).

#include <cstdint>
#include <functional>
#include <istream>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace formpursuit {

/// Checks one complete row `row` (item `index`, no newline) of a file to resume and appends
/// the item's numbers (as the job's evaluator gives them in Chunk::values) to `values`.
/// Returns "" if the row is acceptable, else the reason (e.g. "expected 7 fields, got 6").
using RowParser = std::function<std::string(std::uint64_t index, std::string_view row, std::vector<double>& values)>;

/// The comma-separated fields of one row (the batch files quote nothing), empty ones included.
std::vector<std::string_view> csv_fields(std::string_view row);

/// The digests of a batch file's rows (docs/robustness.md, "Resume: the digest file"): the
/// file PATH.digest beside PATH, a first line "formpursuit-digest 1 B" and then one line per
/// complete block of B rows, the 64-bit FNV-1a hash of the block's bytes in 16 hex digits.
/// Written as the rows are (so that the CSV bytes stay what they always were), read by --resume
/// to find a changed row anywhere in the file.
struct RowDigests {
  std::uint64_t rows_per_block{1};
  std::vector<std::uint64_t> blocks;  ///< one per complete block, in order
};

/// PATH.digest, the digest file of the batch file `path`.
std::string digest_path(const std::string& path);

/// Turns rows as they are appended into the digest file's lines.
class DigestWriter {
 public:
  /// Starts at row 0 (with the header line) or continues after `blocks` complete blocks.
  explicit DigestWriter(std::uint64_t rows_per_block);
  /// The first line of a digest file.
  std::string header() const;
  /// Takes complete rows (each ending with a newline) and returns the lines of the blocks
  /// they complete (empty if none).
  std::string add(std::string_view rows);

 private:
  std::uint64_t rows_per_block_;
  std::uint64_t in_block_{0};
  std::uint64_t hash_;
};

/// Reads `path`'s digest file: nullopt if there is none.
/// @throws UsageError naming the digest file if it is not one this release writes.
std::optional<RowDigests> read_row_digests(const std::string& path);

/// The complete rows of an existing file, for --resume.
struct ResumedRows {
  bool exists{false};
  std::uint64_t rows{0};
  std::uintmax_t valid_bytes{0};    ///< header and complete rows; a partial last line is beyond
  std::vector<double> values;       ///< the parser's numbers, row after row
  std::string first_row, last_row;  ///< with newline, empty if none
  /// With digests: the first block whose rows do not hash to its digest (rows, valid_bytes,
  /// values and last_row then end before it) and its rows as the file holds them.
  std::optional<std::uint64_t> mismatched_block;
  std::string mismatched_rows;
};

/// Reads `path` for --resume. A missing file, or one without a complete header line, has no
/// rows (exists is true for the latter, valid_bytes 0: it is rewritten). With `digests`, only
/// rows of complete blocks that match their digest are kept: reading stops at the first block
/// that does not (mismatched_block), and rows after the last digest are left out (they are
/// recomputed, fewer than a block).
/// @throws UsageError if the header differs from `header` (the file was written by another
///         command, scenario or options) or `parse_row` refuses a complete row (naming its line).
ResumedRows read_resumed_rows(const std::string& path, const std::string& header, const RowParser& parse_row,
                              const RowDigests* digests = nullptr);

/// The same on an open stream (`path` names it in messages); read_resumed_rows opens the file
/// and calls this.
/// @throws UsageError as read_resumed_rows.
ResumedRows read_resumed_stream(std::istream& in, const std::string& path, const std::string& header,
                                const RowParser& parse_row, const RowDigests* digests = nullptr);

/// The montecarlo row check: `columns` fields, field 0 the sample number `index`, the field
/// at `network_column` the network abscissa (appended to `values`) and the next one the
/// stable flag 0 or 1 (appended as 0.0 or 1.0). Returns "" or the reason, as a RowParser.
std::string check_sample_row(std::size_t columns, std::size_t network_column, std::uint64_t index,
                             std::string_view row, std::vector<double>& values);

}  // namespace formpursuit
