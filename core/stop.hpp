// Graceful stop on SIGINT and SIGTERM (a batch system's notice before it kills a
// job, or Ctrl-C): the first signal only sets a flag, which the run loop reads
// after each step; it then stops at its next sample step, writes its checkpoint
// and summary (status "stopped") and exits with code kExitStopped, so that
// `lbdem run --restart DIR` continues it bit for bit. A second SIGINT or SIGTERM
// ends the process at once with the signal's default action (earlier results are
// safe: every file is written to a temporary name and renamed). SIGUSR1 asks for
// the same stop but never ends a run at once: a sweep passes a stop on to its
// cases with it (a terminal's Ctrl-C reaches the cases and the sweep alike, and
// must not count twice), and batch systems can send it ahead of a time limit.

#pragma once

namespace lbdem {

inline constexpr int kExitStopped = 4;  // stopped early with a checkpoint; --restart continues

// Installs the handlers (with SA_RESTART, so that no file write sees EINTR).
// on_second: called from the handler on the second SIGINT / SIGTERM, before the
// default action (async-signal-safe work only; nullptr: none).
void install_stop_handlers(void (*on_second)() = nullptr);
// 0 while no signal came, else the first one's number.
int stop_signal();
// "SIGINT", "SIGTERM", "SIGUSR1" or "signal N".
const char* signal_name(int sig);

}  // namespace lbdem
