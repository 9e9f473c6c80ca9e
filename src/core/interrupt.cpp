#include "hyservo/core/interrupt.hpp"

#include <atomic>

namespace hyservo {
namespace {

std::atomic<bool> g_stop{false};
std::atomic<unsigned long> g_requests{0};
static_assert(std::atomic<bool>::is_always_lock_free, "request_stop must be async-signal-safe");
static_assert(std::atomic<unsigned long>::is_always_lock_free,
              "request_stop must be async-signal-safe");

}  // namespace

void request_stop() noexcept {
  g_requests.fetch_add(1, std::memory_order_relaxed);
  g_stop.store(true, std::memory_order_relaxed);
}

void clear_stop_request() noexcept {
  g_stop.store(false, std::memory_order_relaxed);
}

bool stop_requested() noexcept {
  return g_stop.load(std::memory_order_relaxed);
}

unsigned long stop_requests() noexcept {
  return g_requests.load(std::memory_order_relaxed);
}

}  // namespace hyservo
