#include "formpursuit/batch/resume_file.hpp"

#include <charconv>
#include <cstdio>
#include <cstdlib>
#include <fstream>

#include "formpursuit/core/errors.hpp"
#include "formpursuit/core/format.hpp"

namespace formpursuit {

namespace {

constexpr std::uint64_t kFnvOffset = 14695981039346656037ull, kFnvPrime = 1099511628211ull;
constexpr std::string_view kDigestMagic = "formpursuit-digest 1 ";

std::uint64_t fnv1a(std::uint64_t h, std::string_view bytes) {
  for (const char c : bytes) h = (h ^ static_cast<unsigned char>(c)) * kFnvPrime;
  return h;
}

std::string hex16(std::uint64_t v) {
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(v));
  return buf;
}

/// Parses a whole number of up to 20 digits; nullopt otherwise.
std::optional<std::uint64_t> parse_count(std::string_view text, int base) {
  std::uint64_t v = 0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), v, base);
  if (ec != std::errc() || end != text.data() + text.size() || text.empty()) return std::nullopt;
  return v;
}

/// The verified prefix of a digest-checked read: where the file is cut back to.
struct VerifiedPrefix {
  std::uint64_t rows{0};
  std::uintmax_t bytes{0};
  std::size_t values{0};
  std::string last_row;
};

/// Keeps only the verified prefix of `e` (rows past the last matching digest are recomputed).
void cut_to(ResumedRows& e, const VerifiedPrefix& v) {
  if (e.rows == v.rows) return;
  e.rows = v.rows;
  e.valid_bytes = v.bytes;
  e.values.resize(v.values);
  e.last_row = v.last_row;
  if (v.rows == 0) e.first_row.clear();
}

}  // namespace

std::vector<std::string_view> csv_fields(std::string_view row) { return split_text(row, ','); }

std::string digest_path(const std::string& path) { return path + ".digest"; }

DigestWriter::DigestWriter(std::uint64_t rows_per_block)
    : rows_per_block_(rows_per_block ? rows_per_block : 1), hash_(kFnvOffset) {}

std::string DigestWriter::header() const { return std::string(kDigestMagic) + std::to_string(rows_per_block_) + "\n"; }

std::string DigestWriter::add(std::string_view rows) {
  std::string lines;
  while (!rows.empty()) {
    const std::size_t end = rows.find('\n');
    const std::size_t n = end == std::string_view::npos ? rows.size() : end + 1;
    hash_ = fnv1a(hash_, rows.substr(0, n));
    rows.remove_prefix(n);
    if (++in_block_ < rows_per_block_) continue;
    lines += hex16(hash_) + "\n";
    in_block_ = 0;
    hash_ = kFnvOffset;
  }
  return lines;
}

std::optional<RowDigests> read_row_digests(const std::string& path) {
  const std::string name = digest_path(path);
  std::ifstream in(name, std::ios::binary);
  if (!in) return std::nullopt;
  const auto bad = [&](const std::string& why) {
    return UsageError("--resume: " + name + " is not a digest file of this release (" + why +
                      "); rerun without --resume to start over");
  };
  std::string line;
  if (!std::getline(in, line) || in.eof() || !line.starts_with(kDigestMagic)) throw bad("line 1");
  RowDigests d;
  const auto block = parse_count(std::string_view(line).substr(kDigestMagic.size()), 10);
  if (!block || *block == 0) throw bad("line 1");
  d.rows_per_block = *block;
  while (std::getline(in, line)) {
    if (in.eof()) break;  // a partial last line: the run stopped while writing it
    const auto v = line.size() == 16 ? parse_count(line, 16) : std::nullopt;
    if (!v) throw bad("line " + std::to_string(d.blocks.size() + 2));
    d.blocks.push_back(*v);
  }
  return d;
}

ResumedRows read_resumed_rows(const std::string& path, const std::string& header, const RowParser& parse_row,
                              const RowDigests* digests) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return {};
  return read_resumed_stream(in, path, header, parse_row, digests);
}

ResumedRows read_resumed_stream(std::istream& in, const std::string& path, const std::string& header,
                                const RowParser& parse_row, const RowDigests* digests) {
  ResumedRows e;
  e.exists = true;
  VerifiedPrefix verified;
  std::uint64_t block_hash = kFnvOffset;
  std::string block_rows;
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
      verified.bytes = next;
      continue;
    }
    const std::string why = parse_row(e.rows, line, e.values);
    if (!why.empty()) throw UsageError("--resume: " + path + " line " + std::to_string(line_no) + ": " + why);
    if (e.rows == 0) e.first_row = line + "\n";
    e.last_row = line + "\n";
    ++e.rows;
    e.valid_bytes = offset = next;
    if (!digests) continue;
    const std::uint64_t block = (e.rows - 1) / digests->rows_per_block;
    if (block >= digests->blocks.size()) break;  // no digest (yet): recomputed
    block_hash = fnv1a(block_hash, e.last_row);
    block_rows += e.last_row;
    if (e.rows % digests->rows_per_block != 0) continue;
    if (block_hash != digests->blocks[block]) {
      e.mismatched_block = block;
      e.mismatched_rows = std::move(block_rows);
      break;
    }
    verified = {e.rows, e.valid_bytes, e.values.size(), e.last_row};
    block_hash = kFnvOffset;
    block_rows.clear();
  }
  if (digests && have_header) cut_to(e, verified);
  return e;
}

std::string check_sample_row(std::size_t columns, std::size_t network_column, std::uint64_t index,
                             std::string_view row, std::vector<double>& values) {
  const auto fields = csv_fields(row);
  if (fields.size() != columns)
    return "expected " + std::to_string(columns) + " fields, got " + std::to_string(fields.size());
  if (fields[0] != std::to_string(index))
    return "expected sample " + std::to_string(index) + ", got '" + std::string(fields[0]) + "'";
  const std::string net(fields[network_column]);
  const std::string_view stable = fields[network_column + 1];
  if (stable != "0" && stable != "1") return "the stable column must be 0 or 1";
  values.push_back(std::strtod(net.c_str(), nullptr));
  values.push_back(stable == "1" ? 1.0 : 0.0);
  return {};
}

}  // namespace formpursuit
