#include "signals.hpp"

#include <atomic>
#include <csignal>
#include <iostream>
#include <new>

#include "hyservo/core/interrupt.hpp"

namespace hyservo::cli {
namespace {

std::atomic<int> g_signal{0};
static_assert(std::atomic<int>::is_always_lock_free, "used from a signal handler");

extern "C" void on_stop_signal(int sig) {
  g_signal.store(sig, std::memory_order_relaxed);
  hyservo::request_stop();
  std::signal(sig, SIG_DFL);  // a second one ends the process
}

}  // namespace

void install_stop_signals() noexcept {
  std::signal(SIGINT, on_stop_signal);
  std::signal(SIGTERM, on_stop_signal);
  // Past a file-size limit (ulimit -f) a write then fails with EFBIG, which every writer reports
  // as it reports a full disk (naming the file, the staging folder removed), instead of the
  // process dying by SIGXFSZ with no message and its staging folder left behind.
  std::signal(SIGXFSZ, SIG_IGN);
}

std::string failure_text(const std::exception& e) {
  if (dynamic_cast<const std::bad_alloc*>(&e) != nullptr) return "out of memory (std::bad_alloc)";
  return e.what();
}

int stop_signal() noexcept {
  return g_signal.load(std::memory_order_relaxed);
}

int interrupted_exit(const char* command) {
  const int sig = stop_signal();
  std::cerr << "hyservo " << command << ": interrupted by "
            << (sig == SIGTERM ? "SIGTERM" : "SIGINT")
            << "; the new results were discarded and the output folder is as it was\n";
  return 128 + sig;
}

}  // namespace hyservo::cli
