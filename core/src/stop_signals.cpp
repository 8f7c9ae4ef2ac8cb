// install_stop_signals (see stop_signals.hpp).
#include "retarget/stop_signals.hpp"

#include <signal.h>

#include <csignal>

namespace retarget {

void install_stop_signals(void (*handler)(int)) {
  struct sigaction action {};
  action.sa_handler = handler;
  sigemptyset(&action.sa_mask);
  action.sa_flags = SA_RESTART;
  sigaction(SIGINT, &action, nullptr);
  sigaction(SIGTERM, &action, nullptr);
  std::signal(SIGXFSZ, SIG_IGN);
}

}  // namespace retarget
