// FNV-1a, 64 bit: a digest of text that is the same on every platform and standard library, for
// what must know its inputs again (a study's scenario, a benchmark step, an FMU's GUID). Not a
// cryptographic hash: it tells inputs apart, it does not authenticate them.
#pragma once

#include <cstdint>
#include <string_view>

namespace hyservo {

class Fnv1a {
 public:
  constexpr Fnv1a& add(std::string_view text) noexcept {
    for (const char c : text) add_byte(static_cast<unsigned char>(c));
    return *this;
  }
  constexpr Fnv1a& add_byte(unsigned char byte) noexcept {
    hash_ = (hash_ ^ byte) * kPrime;
    return *this;
  }
  constexpr std::uint64_t value() const noexcept { return hash_; }

 private:
  static constexpr std::uint64_t kOffsetBasis = 14695981039346656037ULL;
  static constexpr std::uint64_t kPrime = 1099511628211ULL;
  std::uint64_t hash_ = kOffsetBasis;
};

}  // namespace hyservo
