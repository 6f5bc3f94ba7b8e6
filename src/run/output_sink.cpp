#include "formpursuit/run/output_sink.hpp"

#include "formpursuit/core/format.hpp"
#include "formpursuit/core/output_file.hpp"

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

/// The CSV through the one output-file writer (core/output_file: a temporary file renamed
/// over the destination when complete, devices and FIFOs written into), buffered in 64 kB
/// pieces so that a row costs no system call.
class CsvSink::File {
 public:
  explicit File(std::string path) : file_(std::move(path)) { buffer_.reserve(1 << 16); }

  void text(std::string_view s) { buffer_.append(s); flush_if_full(); }
  /// One number, round-trip exact (format_exact: the shortest text), preceded by a comma
  /// unless first in its row.
  void number(double v, bool first) {
    if (!first) buffer_.push_back(',');
    append_exact(buffer_, v);
  }
  void end_row() { buffer_.push_back('\n'); flush_if_full(); }

  void commit() {
    write_out();
    file_.commit();
  }

 private:
  void flush_if_full() { if (buffer_.size() > (1 << 16) - 4096) write_out(); }
  void write_out() {
    if (!buffer_.empty()) file_.write(buffer_);
    buffer_.clear();
  }

  AtomicFile file_;
  std::string buffer_;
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
