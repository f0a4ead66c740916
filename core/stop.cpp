#include "core/stop.hpp"

#include <csignal>
#include <cstdio>

namespace lbdem {

namespace {
volatile std::sig_atomic_t g_signal = 0;  // the first stop signal
volatile std::sig_atomic_t g_hard = 0;    // SIGINT and SIGTERM seen
void (*g_on_second)() = nullptr;

extern "C" void on_stop_signal(int sig) {
  if (sig != SIGUSR1) {
    if (g_hard != 0) {  // the second SIGINT / SIGTERM: the default action (terminate) now
      if (g_on_second) g_on_second();
      std::signal(sig, SIG_DFL);
      std::raise(sig);
      return;
    }
    g_hard = 1;
  }
  if (g_signal == 0) g_signal = sig;
}
}  // namespace

void install_stop_handlers(void (*on_second)()) {
  g_on_second = on_second;
  struct sigaction sa = {};
  sa.sa_handler = on_stop_signal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = SA_RESTART;
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
  sigaction(SIGUSR1, &sa, nullptr);
}

int stop_signal() { return int(g_signal); }

const char* signal_name(int sig) {
  static char buf[32];
  if (sig == SIGINT) return "SIGINT";
  if (sig == SIGTERM) return "SIGTERM";
  if (sig == SIGUSR1) return "SIGUSR1";
  std::snprintf(buf, sizeof buf, "signal %d", sig);
  return buf;
}

}  // namespace lbdem
