#pragma once
/// @file
/// Progress: the one progress display of long runs (`simulate`, `montecarlo`, `sweep`,
/// `robust`), on standard error. The engines report (done, total) through a callback; this
/// reporter decides what to print and when (docs/interface.md, "Progress"):
///   - stderr a terminal (and not --no-progress): one line, rewritten in place (`\r`) at most
///     ten times a second, erased when the run ends;
///   - stderr not a terminal (a log file, a pipe): one line `progress: ...` at most every 5 s,
///     the first after 5 s of run time, so a run shorter than 5 s prints nothing (automatic),
///     or, with --progress, also a line at the start and one at the end;
///   - --no-progress: nothing.
/// Never on standard output: the results there stay byte-identical whatever the display.

#include <atomic>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <functional>
#include <mutex>
#include <string>

namespace formpursuit {

/// `--progress` (always), `--no-progress` (never), neither (automatic).
enum class ProgressMode { automatic, always, never };

class ProgressReporter {
 public:
  using Clock = std::chrono::steady_clock;

  /// Interval of the lines when the stream is not a terminal.
  static constexpr std::chrono::seconds kLogInterval{5};
  /// Interval of the rewrites of a terminal's line.
  static constexpr std::chrono::milliseconds kTerminalInterval{100};

  /// `label` names the run ("simulate", "montecarlo"), `unit` what is counted ("s" for
  /// simulated time, "samples", "points"). `terminal` overrides the isatty test of `stream`
  /// (for tests).
  ProgressReporter(ProgressMode mode, std::string label, std::string unit, std::FILE* stream = stderr,
                   int terminal = -1);
  ~ProgressReporter();
  ProgressReporter(const ProgressReporter&) = delete;
  ProgressReporter& operator=(const ProgressReporter&) = delete;

  /// `done` of `total` (any thread; cheap when nothing is due: one clock read and an atomic
  /// load). Values done >= total count as the end only through finish().
  void update(double done, double total);

  /// The end of the run: erases the terminal's line; with --progress on a log, the last line.
  /// Called by the destructor if not before; idempotent.
  void finish();

  /// The callback form for the engines' options (std::function<void(double, double)>); empty
  /// when the mode prints nothing, so that an engine skips the calls altogether.
  std::function<void(double, double)> callback();

  /// Erases the terminal's line before other output goes to the terminal (a table row); the
  /// next update draws it again. Nothing to do on a log.
  void clear_line();

  /// True when this reporter may print anything.
  bool enabled() const { return enabled_; }

 private:
  void print(double done, double total, bool final_line);

  ProgressMode mode_;
  std::string label_;
  std::string unit_;
  std::FILE* stream_;
  bool terminal_{false};
  bool enabled_{false};
  Clock::time_point start_;
  std::atomic<std::int64_t> next_due_ns_{0};  ///< since start_
  std::mutex mutex_;
  std::atomic<double> latest_done_{0.0}, latest_total_{0.0};  ///< of the latest update, printed or not
  bool printed_{false};
  bool finished_{false};
};

}  // namespace formpursuit
