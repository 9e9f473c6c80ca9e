// A C++ call's Ctrl-C handling in the module (module.cpp, py_tools.cpp).
#pragma once

#include <pybind11/pybind11.h>

#include <atomic>
#include <csignal>

#include "hyservo/core/interrupt.hpp"

namespace hyservo::python {

// While a C++ call runs: SIGINT requests a stop (the run ends at the next check) instead of
// waiting for Python's handler, which cannot run without the GIL. Installed only on Python's
// main thread, where Python's own handler lives; restored afterwards. The stop request is the
// process's, so Ctrl-C stops every call running at that moment, in any thread, and each raises
// KeyboardInterrupt (a call in another thread was cut short silently). The request is cleared
// only when no call runs any more, so that every running call sees it.
class InterruptScope {
 public:
  InterruptScope() : requests_(stop_requests()) {
    if (running_.fetch_add(1) == 0) clear_stop_request();  // none left from an earlier Ctrl-C
    const pybind11::module_ threading = pybind11::module_::import("threading");
    main_ = threading.attr("current_thread")().is(threading.attr("main_thread")());
    if (!main_) return;
    struct sigaction sa {};
    sa.sa_handler = [](int) { request_stop(); };
    sigemptyset(&sa.sa_mask);
    sigaction(SIGINT, &sa, &previous_);
  }
  InterruptScope(const InterruptScope&) = delete;
  InterruptScope& operator=(const InterruptScope&) = delete;
  ~InterruptScope() {
    if (main_) sigaction(SIGINT, &previous_, nullptr);
    if (running_.fetch_sub(1) == 1) clear_stop_request();
  }
  /// After the call: KeyboardInterrupt if a stop was requested while it ran, or is still set
  /// (a call begun after a request that others are still stopping for was cut short too).
  void raise_if_interrupted() {
    if (stop_requests() == requests_ && !stop_requested()) return;
    PyErr_SetNone(PyExc_KeyboardInterrupt);
    throw pybind11::error_already_set();
  }

 private:
  static inline std::atomic<int> running_{0};  // the calls in an InterruptScope, in all threads
  unsigned long requests_;                     // stop_requests() when the call began
  bool main_ = false;
  struct sigaction previous_ {};
};

}  // namespace hyservo::python
