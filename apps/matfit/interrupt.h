// SIGINT and SIGTERM during a long command: the first asks the work to stop at the next safe
// point (the end of the GA's generation, the next evaluation of other methods, the end of the
// current fit of a study), after which the command writes everything with the best so far and
// exits with kInterruptedExit; a second one kills the process as usual.
#pragma once

#include <atomic>

namespace matfit::app {

inline constexpr int kInterruptedExit = 130;  // 128 + SIGINT, as shells report it

class InterruptGuard {
public:
    InterruptGuard();   // installs the handlers
    ~InterruptGuard();  // restores the previous ones
    InterruptGuard(const InterruptGuard&) = delete;
    InterruptGuard& operator=(const InterruptGuard&) = delete;

    // Set by the first SIGINT or SIGTERM (from the handler: lock-free, async-signal-safe).
    static const std::atomic<bool>& requested();
    static int signal_number();  // which one, 0 if none
};

}  // namespace matfit::app
