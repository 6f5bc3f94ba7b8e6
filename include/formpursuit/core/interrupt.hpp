#pragma once
/// @file
/// Interrupt: the one SIGINT handler of the library and the executable. Long runs poll a
/// cancelled() predicate instead of dying in the middle of a write, so that they can leave
/// their output in a defined state (no file, or a file of complete rows) and exit 130.

namespace formpursuit {

/// For the whole process outside an InterruptGuard: SIGINT writes `error: interrupted` (and a
/// newline) to standard error and ends the process with exit code 130 at once (write(2) and
/// _exit(2) only: async-signal-safe). For commands that cannot stop halfway in a defined state
/// by polling (analyze, generate): they then leave no output file (results are written only
/// when complete) and, unlike the default action, say why they ended. A guard's destructor
/// restores this handler.
void exit_on_interrupt();

/// While alive, SIGINT only sets a process-wide flag (the handler is async-signal-safe: one
/// lock-free atomic store); the previous handler is restored by the destructor. Constructing a
/// guard clears the flag, so each run starts uncancelled. Guards do not nest: create one per
/// run, on the thread that owns the run.
class InterruptGuard {
 public:
  InterruptGuard();
  ~InterruptGuard();
  InterruptGuard(const InterruptGuard&) = delete;
  InterruptGuard& operator=(const InterruptGuard&) = delete;

  /// True once SIGINT has arrived since this guard was installed (safe from any thread).
  bool cancelled() const;

 private:
  void (*previous_)(int);
};

}  // namespace formpursuit
