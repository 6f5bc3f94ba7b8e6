#include "formpursuit/core/interrupt.hpp"

#include <atomic>
#include <csignal>

namespace formpursuit {
namespace {

// Lock-free, so storing from the handler is async-signal-safe.
std::atomic<bool> g_interrupted{false};
static_assert(std::atomic<bool>::is_always_lock_free);

extern "C" void on_interrupt(int) { g_interrupted.store(true); }

}  // namespace

InterruptGuard::InterruptGuard() {
  g_interrupted.store(false);
  previous_ = std::signal(SIGINT, on_interrupt);
}

InterruptGuard::~InterruptGuard() { std::signal(SIGINT, previous_ == SIG_ERR ? SIG_DFL : previous_); }

bool InterruptGuard::cancelled() const { return g_interrupted.load(); }

}  // namespace formpursuit
