#include "formpursuit/run/output_sink.hpp"

#include "formpursuit/core/format.hpp"

#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <stdexcept>
#include <string_view>

namespace formpursuit {

std::vector<std::string> output_columns(const Scenario& scenario, const std::vector<std::size_t>& indices) {
  std::vector<std::string> columns;
  for (std::size_t i : indices) {
    const std::string id = std::to_string(scenario.drones[i].id);
    for (const char* q : {"p", "v", "u", "e", "eta", "rhat"})
      for (const char* axis : {"_x", "_y", "_z"}) columns.push_back(std::string(q) + id + axis);
  }
  for (const char* axis : {"r0_x", "r0_y", "r0_z"}) columns.emplace_back(axis);
  return columns;
}

std::string csv_header(const Scenario& scenario, const std::vector<std::size_t>& indices) {
  std::string h = "t";
  for (const std::string& c : output_columns(scenario, indices)) h += "," + c;
  return h;
}

// ---------------------------------------------------------------------------------------
// MemorySink

void MemorySink::begin(const Scenario& scenario, const std::vector<std::size_t>& drones) {
  drones_ = drones;
  columns_ = output_columns(scenario, drones);
  times_.clear();
  values_.clear();
}

void MemorySink::row(double t, const Outputs& outputs) {
  times_.push_back(t);
  for_each_output_value(outputs, drones_, [this](double v) { values_.push_back(v); });
}

Eigen::MatrixXd MemorySink::values() const {
  const auto rows = static_cast<Eigen::Index>(times_.size()), cols = static_cast<Eigen::Index>(columns_.size());
  return Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(values_.data(), rows,
                                                                                                  cols);
}

// ---------------------------------------------------------------------------------------
// CsvSink

/// The CSV goes to a temporary file beside the destination and is renamed over it only when
/// complete, so a failed or interrupted run never leaves a half-written file.
class CsvSink::File {
 public:
  explicit File(std::string path) : path_(std::move(path)) {
    const std::filesystem::path dest(path_);
    const std::string base = dest.filename().string();
    temp_ = (dest.parent_path() / ("." + base + ".tmp-" + std::to_string(::getpid()))).string();
    file_ = std::fopen(temp_.c_str(), "wx");  // exclusive: never clobber another file
    if (!file_) throw std::runtime_error("cannot write " + path_ + ": " + std::strerror(errno));
    buffer_.reserve(1 << 16);
  }
  ~File() {
    if (file_) std::fclose(file_);
    if (!committed_) std::remove(temp_.c_str());
  }
  File(const File&) = delete;
  File& operator=(const File&) = delete;

  void text(std::string_view s) { buffer_.append(s); flush_if_full(); }
  /// One number, round-trip exact (%.17g), preceded by a comma unless first in its row.
  void number(double v, bool first) {
    if (!first) buffer_.push_back(',');
    append_exact(buffer_, v);
  }
  void end_row() { buffer_.push_back('\n'); flush_if_full(); }

  void commit() {
    write_out();
    if (std::fflush(file_) != 0 || std::ferror(file_)) fail();
    if (std::fclose(file_) != 0) { file_ = nullptr; fail(); }
    file_ = nullptr;
    if (std::rename(temp_.c_str(), path_.c_str()) != 0) fail();
    committed_ = true;
  }

 private:
  void flush_if_full() { if (buffer_.size() > (1 << 16) - 4096) write_out(); }
  void write_out() {
    if (!buffer_.empty() && std::fwrite(buffer_.data(), 1, buffer_.size(), file_) != buffer_.size()) fail();
    buffer_.clear();
  }
  [[noreturn]] void fail() { throw std::runtime_error("cannot write " + path_ + ": " + std::strerror(errno)); }

  std::string path_, temp_;
  std::FILE* file_{nullptr};
  std::string buffer_;
  bool committed_{false};
};

CsvSink::CsvSink(std::string path) : path_(std::move(path)) {}
CsvSink::~CsvSink() = default;

void CsvSink::begin(const Scenario& scenario, const std::vector<std::size_t>& drones) {
  drones_ = drones;
  file_ = std::make_unique<File>(path_);
  file_->text(csv_header(scenario, drones_));
  file_->end_row();
}

void CsvSink::row(double t, const Outputs& outputs) {
  file_->number(t, true);
  for_each_output_value(outputs, drones_, [this](double v) { file_->number(v, false); });
  file_->end_row();
}

void CsvSink::end(bool complete) {
  if (!file_) return;
  if (!complete) {
    file_.reset();  // removes the temporary file: nothing is left behind
    return;
  }
  file_->commit();
  committed_ = true;
}

}  // namespace formpursuit
