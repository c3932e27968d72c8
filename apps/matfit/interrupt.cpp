#include "interrupt.h"

#include <csignal>

namespace matfit::app {
namespace {

std::atomic<bool> g_requested{false};
volatile std::sig_atomic_t g_signal = 0;
struct sigaction g_old_int, g_old_term;
static_assert(std::atomic<bool>::is_always_lock_free, "the handler needs a lock-free flag");

void on_signal(int sig) {
    g_signal = sig;
    g_requested.store(true);
    // The next one ends the process: a user who presses Ctrl-C twice wants out now.
    std::signal(sig, SIG_DFL);
}

}  // namespace

InterruptGuard::InterruptGuard() {
    g_requested.store(false);
    g_signal = 0;
    struct sigaction sa {};
    sa.sa_handler = on_signal;
    sigemptyset(&sa.sa_mask);
    sa.sa_flags = SA_RESTART;
    sigaction(SIGINT, &sa, &g_old_int);
    sigaction(SIGTERM, &sa, &g_old_term);
}

InterruptGuard::~InterruptGuard() {
    sigaction(SIGINT, &g_old_int, nullptr);
    sigaction(SIGTERM, &g_old_term, nullptr);
}

const std::atomic<bool>& InterruptGuard::requested() { return g_requested; }
int InterruptGuard::signal_number() { return g_signal; }

}  // namespace matfit::app
