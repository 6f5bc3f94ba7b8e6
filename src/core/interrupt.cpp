#include "formpursuit/core/interrupt.hpp"

#include <atomic>
#include <unistd.h>

#include <csignal>

namespace formpursuit {
namespace {

// Lock-free, so storing from the handler is async-signal-safe.
std::atomic<bool> g_interrupted{false};
static_assert(std::atomic<bool>::is_always_lock_free);

extern "C" void on_interrupt(int) { g_interrupted.store(true); }

extern "C" void exit_interrupted(int) {
  static constexpr char kMessage[] = "error: interrupted\n";
  const ssize_t written = ::write(STDERR_FILENO, kMessage, sizeof kMessage - 1);
  (void)written;  // nothing to do if stderr is gone: the exit code still says it
  ::_exit(130);
}

}  // namespace

void exit_on_interrupt() { std::signal(SIGINT, exit_interrupted); }

InterruptGuard::InterruptGuard() {
  g_interrupted.store(false);
  previous_ = std::signal(SIGINT, on_interrupt);
}

InterruptGuard::~InterruptGuard() { std::signal(SIGINT, previous_ == SIG_ERR ? SIG_DFL : previous_); }

bool InterruptGuard::cancelled() const { return g_interrupted.load(); }

}  // namespace formpursuit
