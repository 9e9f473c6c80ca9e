// Controllers that misbehave on purpose, for the tests of how the simulator meets them.
#pragma once

#include <array>
#include <cstddef>
#include <limits>
#include <memory>
#include <span>
#include <string>
#include <utility>

#include "hyservo/control/controller.hpp"
#include "hyservo/registry.hpp"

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

/// Commands 0 V, with one internal signal `ratio` that is NaN from the period `from` on.
class NanInternalFrom final : public Controller {
 public:
  explicit NanInternalFrom(long from) : from_(from) {}
  const char* name() const noexcept override { return "nan_internal_from"; }
  void reset() noexcept override { k_ = 0; }
  double step(const Measurement&, const ReferenceSample&) noexcept override {
    ++k_;
    return 0.0;
  }
  std::span<const char* const> internal_names() const noexcept override { return names_; }
  double internal(std::size_t) const noexcept override {
    return k_ > from_ ? std::numeric_limits<double>::quiet_NaN() : 1.0;
  }

 private:
  static constexpr std::array<const char*, 1> names_ = {"ratio"};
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

/// A controller `name` with no gains, made by `make()`, registered for the scope's lifetime (taken
/// back however the test leaves it).
class ScopedController {
 public:
  template <class Make>
  ScopedController(std::string name, std::string description, Make make) : name_(name) {
    ControllerSpec spec;
    spec.name = name;
    spec.label = std::move(name);
    spec.description = std::move(description);
    spec.make = [make](const ControllerContext&, GainValues) -> std::unique_ptr<Controller> {
      return make();
    };
    Registry::instance().add_controller(std::move(spec));
  }
  ~ScopedController() { Registry::instance().remove_controller(name_); }
  ScopedController(const ScopedController&) = delete;
  ScopedController& operator=(const ScopedController&) = delete;

 private:
  std::string name_;
};

}  // namespace hyservo::test
