#include "formpursuit/core/progress.hpp"

#include <unistd.h>

#include <cmath>

#include "formpursuit/core/format.hpp"

namespace formpursuit {
namespace {

std::int64_t nanoseconds(std::chrono::steady_clock::duration d) {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(d).count();
}

/// 12.3 s, 4.5 min, 2.1 h.
std::string duration_text(double seconds) {
  if (!std::isfinite(seconds) || seconds < 0) return "?";
  if (seconds < 120) return format_significant(seconds, 3) + " s";
  if (seconds < 7200) return format_significant(seconds / 60, 3) + " min";
  return format_significant(seconds / 3600, 3) + " h";
}

}  // namespace

ProgressReporter::ProgressReporter(ProgressMode mode, std::string label, std::string unit, std::FILE* stream,
                                   int terminal)
    : mode_(mode), label_(std::move(label)), unit_(std::move(unit)), stream_(stream), start_(Clock::now()) {
  terminal_ = terminal >= 0 ? terminal != 0 : (stream_ && ::isatty(::fileno(stream_)) == 1);
  enabled_ = stream_ != nullptr && mode_ != ProgressMode::never;
  // A log's first line is due after kLogInterval (automatic) or at once (--progress).
  const bool at_once = terminal_ || mode_ == ProgressMode::always;
  next_due_ns_.store(at_once ? 0 : nanoseconds(kLogInterval));
}

ProgressReporter::~ProgressReporter() { finish(); }

std::function<void(double, double)> ProgressReporter::callback() {
  if (!enabled_) return {};
  return [this](double done, double total) { update(done, total); };
}

void ProgressReporter::update(double done, double total) {
  if (!enabled_) return;
  latest_done_.store(done, std::memory_order_relaxed);
  latest_total_.store(total, std::memory_order_relaxed);
  const std::int64_t now = nanoseconds(Clock::now() - start_);
  if (now < next_due_ns_.load(std::memory_order_relaxed)) return;
  std::unique_lock lock(mutex_, std::try_to_lock);
  if (!lock.owns_lock() || finished_) return;  // another thread is printing: skip this one
  if (now < next_due_ns_.load(std::memory_order_relaxed)) return;
  next_due_ns_.store(now + nanoseconds(terminal_ ? std::chrono::nanoseconds(kTerminalInterval)
                                                 : std::chrono::nanoseconds(kLogInterval)));
  print(done, total, false);
}

void ProgressReporter::print(double done, double total, bool final_line) {
  const double elapsed = std::chrono::duration<double>(Clock::now() - start_).count();
  const double share = total > 0 ? std::min(1.0, done / total) : 0.0;
  std::string text = label_ + ": " + format_significant(done, 6) + " / " + format_significant(total, 6) + " " + unit_ +
                     " (" + format_significant(100.0 * share, 3) + " %), elapsed " + duration_text(elapsed);
  if (!final_line && share > 0 && share < 1) text += ", ETA " + duration_text(elapsed * (1 - share) / share);
  if (terminal_) {
    std::fprintf(stream_, "\r%s\033[K", text.c_str());  // rewrite the line, erase what is left of the last one
  } else {
    std::fprintf(stream_, "progress: %s\n", text.c_str());
  }
  std::fflush(stream_);
  printed_ = true;
}

void ProgressReporter::clear_line() {
  if (!enabled_ || !terminal_) return;
  const std::lock_guard lock(mutex_);
  if (!printed_ || finished_) return;
  std::fputs("\r\033[K", stream_);
  std::fflush(stream_);
  printed_ = false;
  next_due_ns_.store(0);
}

void ProgressReporter::finish() {
  if (!enabled_) return;
  const std::lock_guard lock(mutex_);
  if (finished_) return;
  finished_ = true;
  if (terminal_) {
    if (printed_) {
      std::fputs("\r\033[K", stream_);  // leave the terminal as it was
      std::fflush(stream_);
    }
  } else if (mode_ == ProgressMode::always) {
    print(latest_done_.load(), latest_total_.load(), true);
  }
}

}  // namespace formpursuit
