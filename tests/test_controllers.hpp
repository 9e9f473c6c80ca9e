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

/// More internal signals than a recorded row holds: simulate() refuses it, recording or not.
class TooManyInternals final : public Controller {
 public:
  const char* name() const noexcept override { return "too_many_internals"; }
  void reset() noexcept override {}
  double step(const Measurement&, const ReferenceSample&) noexcept override { return 0.0; }
  std::span<const char* const> internal_names() const noexcept override { return kNames; }
  double internal(std::size_t) const noexcept override { return 0.0; }

 private:
  static constexpr std::array<const char*, 20> kNames{"a", "b", "c", "d", "e", "f", "g",
                                                      "h", "i", "j", "k", "l", "m", "n",
                                                      "o", "p", "q", "r", "s", "t"};
};

// Internal signals named `Names` (as a plugin might name them).
template <std::size_t N>
class NamedInternals final : public Controller {
 public:
  explicit NamedInternals(std::array<const char*, N> names) : names_(names) {}
  const char* name() const noexcept override { return "named_internals"; }
  void reset() noexcept override {}
  double step(const Measurement&, const ReferenceSample&) noexcept override { return 0.0; }
  std::span<const char* const> internal_names() const noexcept override { return names_; }
  double internal(std::size_t) const noexcept override { return 0.0; }

 private:
  std::array<const char*, N> names_;
};

}  // namespace hyservo::test
