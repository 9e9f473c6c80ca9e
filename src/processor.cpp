#include "hyservo/processor.hpp"

#include <atomic>
#include <cstdlib>
#include <string_view>

namespace hyservo {
namespace {

bool processor_has_avx2_code() noexcept {
#if HYSERVO_HAS_AVX2_CODE
  // GCC's and Clang's checks of AVX also ask the operating system whether it saves the AVX
  // registers (XGETBV). __builtin_cpu_init: in case this runs before libgcc's own constructor.
  __builtin_cpu_init();
  return __builtin_cpu_supports("avx") && __builtin_cpu_supports("avx2") &&
         __builtin_cpu_supports("fma") && __builtin_cpu_supports("bmi") &&
         __builtin_cpu_supports("bmi2");
#else
  return false;
#endif
}

bool environment_allows_avx2() noexcept {
  const char* v = std::getenv("HYSERVO_AVX2");  // NOLINT(concurrency-mt-unsafe): read once
  return v == nullptr || std::string_view(v) != "0";
}

std::atomic<bool>& use_avx2() noexcept {
  static std::atomic<bool> on{processor_has_avx2_code() && environment_allows_avx2()};
  return on;
}

}  // namespace

bool lanes_use_avx2() noexcept {
  return use_avx2().load(std::memory_order_relaxed);
}

void set_lanes_use_avx2(bool on) noexcept {
  use_avx2().store(on && processor_has_avx2_code(), std::memory_order_relaxed);
}

}  // namespace hyservo
