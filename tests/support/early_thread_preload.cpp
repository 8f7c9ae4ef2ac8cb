// Preloaded into the CLI by the signal tests (LD_PRELOAD): starts a thread before main() with every
// signal unblocked, as OpenBLAS's pthread build and other libraries do when they load. A process
// that only blocks signals in its own threads then has SIGINT delivered to this one.
#include <pthread.h>
#include <signal.h>
#include <unistd.h>

namespace {

void* idle(void*) {
  for (;;) pause();
  return nullptr;
}

__attribute__((constructor)) void start_early_thread() {
  sigset_t none;
  sigemptyset(&none);
  pthread_sigmask(SIG_SETMASK, &none, nullptr);
  pthread_t thread;
  if (pthread_create(&thread, nullptr, idle, nullptr) == 0) pthread_detach(thread);
}

}  // namespace
