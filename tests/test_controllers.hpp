// Controllers that misbehave on purpose, for the tests of how the simulator meets them.
#pragma once

#include <array>
#include <cstddef>
#include <limits>
#include <span>

#include "hyservo/control/controller.hpp"

namespace hyservo::test {

/// Commands 0 V, then NaN from the period `from` on.
class NanFrom final : public Controller {
 public:
  explicit NanFrom(long from) : from_(from) {}
  const char* name() const noexcept override { return "nan_from"; }
  void reset() noexcept override { k_ = 0; }
  double step(const Measurement&, const ReferenceSample&) noexcept override {
    return k_++ >= from_ ? std::numeric_limits<double>::quiet_NaN() : 0.0;
  }
  std::span<const char* const> internal_names() const noexcept override { return {}; }
  double internal(std::size_t) const noexcept override { return 0.0; }

 private:
  long from_;
  long k_ = 0;
};

// Internal signals named `names` (as a plugin might name them).
template <std::size_t N>
class NamedInternals final : public Controller {
 public:
  explicit NamedInternals(std::array<const char*, N> names, const char* name = "named_internals")
      : names_(names), name_(name) {}
  const char* name() const noexcept override { return name_; }
  void reset() noexcept override {}
  double step(const Measurement&, const ReferenceSample&) noexcept override { return 0.0; }
  std::span<const char* const> internal_names() const noexcept override { return names_; }
  double internal(std::size_t) const noexcept override { return 0.0; }

 private:
  std::array<const char*, N> names_;
  const char* name_;
};

/// More internal signals than a recorded row holds: simulate() refuses it, recording or not.
inline NamedInternals<20> too_many_internals() {
  return NamedInternals<20>({"a", "b", "c", "d", "e", "f", "g", "h", "i", "j",
                             "k", "l", "m", "n", "o", "p", "q", "r", "s", "t"},
                            "too_many_internals");
}

}  // namespace hyservo::test
