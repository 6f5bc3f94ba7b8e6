#pragma once
/// @file
/// Output sinks: where a run's rows go. One row per output time t_k holds, for every drone
/// written (ascending id), p v u e eta rhat (x, y, z each), then r0 (x, y, z): the columns of
/// csv_header() after `t`. The run's summary metrics (max|e|, settling, bias) never depend on
/// the sink.
///   - CsvSink: today's CSV file, %.17g (round-trip exact), written atomically.
///   - MemorySink: the same numbers in memory, times (n_times) and values (n_times x columns),
///     for callers that want arrays (a Python binding, tests).
///   - MetricsOnlySink: stores nothing (sweeps, Monte Carlo): memory independent of n_times.

#include <Eigen/Dense>
#include <cstddef>
#include <memory>
#include <string>
#include <vector>

#include "formpursuit/loop/layout.hpp"
#include "formpursuit/model/scenario.hpp"

namespace formpursuit {

/// The names of one row's columns after `t` for the drones at `indices` (into
/// Scenario::drones): per drone p v u e eta rhat (x, y, z each, e.g. "p3_x"), then r0_x r0_y r0_z.
std::vector<std::string> output_columns(const Scenario& scenario, const std::vector<std::size_t>& indices);

/// The CSV header for the drones at `indices` (into Scenario::drones): `t`, per drone
/// p v u e eta rhat (x, y, z each), then r0_x r0_y r0_z.
std::string csv_header(const Scenario& scenario, const std::vector<std::size_t>& indices);

/// Calls f(value) for every column of one row after t, in csv_header's order.
template <class F>
void for_each_output_value(const Outputs& out, const std::vector<std::size_t>& indices, F&& f) {
  for (std::size_t i : indices) {
    const auto r = static_cast<Eigen::Index>(3 * i);
    for (const Eigen::VectorXd* q : {&out.p, &out.v, &out.u, &out.e, &out.eta, &out.rhat})
      for (Eigen::Index a = 0; a < 3; ++a) f((*q)(r + a));
  }
  for (Eigen::Index a = 0; a < 3; ++a) f(out.r0(a));
}

/// Receives a run's rows.
class OutputSink {
 public:
  virtual ~OutputSink() = default;
  /// Before the first row: the scenario and the drones written (indices, ascending id).
  /// @throws std::runtime_error if the destination cannot be opened.
  virtual void begin(const Scenario& scenario, const std::vector<std::size_t>& drones) = 0;
  /// The row of output time t.
  virtual void row(double t, const Outputs& outputs) = 0;
  /// After the last row. complete is false for an interrupted run: a file sink then leaves
  /// nothing behind.
  /// @throws std::runtime_error if the destination cannot be completed.
  virtual void end(bool complete) = 0;
  /// false: the sink reads no row, so a run may hand it rows with only e and u filled (what
  /// the metrics need) and skip computing the rest (MetricsOnlySink).
  virtual bool wants_rows() const { return true; }
};

/// Stores nothing: the run's metrics alone.
class MetricsOnlySink final : public OutputSink {
 public:
  void begin(const Scenario&, const std::vector<std::size_t>&) override {}
  void row(double, const Outputs&) override {}
  void end(bool) override {}
  bool wants_rows() const override { return false; }
};

/// The rows in memory, numerically identical to the CSV's %.17g values.
class MemorySink final : public OutputSink {
 public:
  void begin(const Scenario& scenario, const std::vector<std::size_t>& drones) override;
  void row(double t, const Outputs& outputs) override;
  void end(bool) override {}

  /// csv_header's names after `t`.
  const std::vector<std::string>& columns() const { return columns_; }
  const std::vector<double>& times() const { return times_; }
  /// times().size() x columns().size().
  Eigen::MatrixXd values() const;

 private:
  std::vector<std::size_t> drones_;
  std::vector<std::string> columns_;
  std::vector<double> times_;
  std::vector<double> values_;  ///< row by row
};

/// The CSV file at `path`: written to a temporary file beside it (opened by begin) and renamed
/// over it by end(true), so a failed or interrupted run never leaves a half-written file.
class CsvSink final : public OutputSink {
 public:
  explicit CsvSink(std::string path);
  ~CsvSink() override;
  CsvSink(const CsvSink&) = delete;
  CsvSink& operator=(const CsvSink&) = delete;

  void begin(const Scenario& scenario, const std::vector<std::size_t>& drones) override;
  void row(double t, const Outputs& outputs) override;
  void end(bool complete) override;

  const std::string& path() const { return path_; }
  /// True once end(true) has renamed the file into place.
  bool committed() const { return committed_; }
  std::size_t drones() const { return drones_.size(); }

 private:
  class File;
  std::string path_;
  std::unique_ptr<File> file_;
  std::vector<std::size_t> drones_;
  bool committed_{false};
};

}  // namespace formpursuit
