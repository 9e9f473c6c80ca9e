// Random numbers that are the same bit for bit on every standard library, thread count and shard:
// a counter-based generator (Philox4x64-10) and the ziggurat transform to Gaussians, both ours.
//
// Philox4x64-10 (Salmon, Moraes, Dror, Shaw, "Parallel random numbers: as easy as 1, 2, 3",
// SC'11): a keyed bijection of a 256-bit counter c = (c0, c1, c2, c3) under a 128-bit key
// k = (k0, k1). Ten rounds of
//     (hi0, lo0) = M0 · c0,  (hi1, lo1) = M1 · c2          (64 × 64 → 128-bit products)
//     c ← (hi1 ⊕ c1 ⊕ k0, lo1, hi0 ⊕ c3 ⊕ k1, lo0)
// with the key bumped by the Weyl constants (k0 += W0, k1 += W1) between rounds;
// M0 = 0xD2E7470EE14C6C93, M1 = 0xCA5A826395121157, W0 = 0x9E3779B97F4A7C15,
// W1 = 0xBB67AE8584CAA73B. One call gives four 64-bit words; the output of any counter is
// computed directly, so a value depends only on (key, counter): which thread, shard or order
// asked for it does not matter. Checked against the Random123 known-answer vectors
// (tests/test_random.cpp).
//
// Gaussians by the ziggurat method (Marsaglia & Tsang, "The ziggurat method for generating
// random variables", J. Stat. Softw. 5(8), 2000) with 256 layers of equal area v under
// f(x) = exp(−x²/2): x_1 = r = 3.6541528853610088, x_0 = v/f(r), x_{i+1} = √(−2 ln(v/x_i +
// f(x_i))), x_256 = 0, v = r f(r) + ∫_r^∞ f. One 64-bit word gives the layer i (bits 0–7), the sign
// (bit 8) and a 53-bit uniform u (bits 11–63); x = u x_i is returned when x < x_{i+1} (99 % of
// draws); otherwise the wedge is tested against f with a fresh uniform, and layer 0 beyond r
// samples the tail by Marsaglia's method (a = −ln U1 / r, b = −ln U2, accept when 2b > a²).
// The result is exact up to the 53-bit resolution of u; the table and the rare wedge and tail
// tests use the C library's exp and log (glibc's for both GCC/libstdc++ and clang/libc++ here).
#pragma once

#include <array>
#include <bit>
#include <cstdint>

namespace hyservo {

using PhiloxCounter = std::array<std::uint64_t, 4>;
using PhiloxKey = std::array<std::uint64_t, 2>;

namespace detail {
__extension__ using Uint128 = unsigned __int128;
inline constexpr std::uint64_t kPhiloxM0 = 0xD2E7470EE14C6C93;
inline constexpr std::uint64_t kPhiloxM1 = 0xCA5A826395121157;
inline constexpr std::uint64_t kPhiloxW0 = 0x9E3779B97F4A7C15;
inline constexpr std::uint64_t kPhiloxW1 = 0xBB67AE8584CAA73B;
}  // namespace detail

/// Philox4x64-10's round keys of one key: round r's key is (k0 + r W0, k1 + r W1), round 0's the
/// key itself. Computed once, they serve every counter under that key (a run's sensor noise: one
/// block a period), which then skips the key schedule.
struct PhiloxRoundKeys {
  static constexpr int kRounds = 10;
  std::array<PhiloxKey, kRounds> round{};
  const PhiloxKey& key() const noexcept { return round[0]; }
};

constexpr PhiloxRoundKeys philox_round_keys(PhiloxKey k) noexcept {
  PhiloxRoundKeys keys;
  for (int r = 0; r < PhiloxRoundKeys::kRounds; ++r) {
    if (r > 0) {
      k[0] += detail::kPhiloxW0;
      k[1] += detail::kPhiloxW1;
    }
    keys.round[static_cast<std::size_t>(r)] = k;
  }
  return keys;
}

/// Philox4x64 with `Rounds` rounds (10: the standard generator) of `c` under round keys `k`.
template <int Rounds = 10>
inline PhiloxCounter philox4x64(PhiloxCounter c, const PhiloxRoundKeys& k) noexcept {
  static_assert(Rounds >= 1 && Rounds <= PhiloxRoundKeys::kRounds);
  using detail::Uint128;
  for (std::size_t round = 0; round < static_cast<std::size_t>(Rounds); ++round) {
    const Uint128 p0 = static_cast<Uint128>(detail::kPhiloxM0) * c[0];
    const Uint128 p1 = static_cast<Uint128>(detail::kPhiloxM1) * c[2];
    c = {static_cast<std::uint64_t>(p1 >> 64) ^ c[1] ^ k.round[round][0],
         static_cast<std::uint64_t>(p1),
         static_cast<std::uint64_t>(p0 >> 64) ^ c[3] ^ k.round[round][1],
         static_cast<std::uint64_t>(p0)};
  }
  return c;
}

/// Philox4x64 with `Rounds` rounds (10: the standard generator) of `c` under `k`.
template <int Rounds = 10>
inline PhiloxCounter philox4x64(PhiloxCounter c, PhiloxKey k) noexcept {
  return philox4x64<Rounds>(c, philox_round_keys(k));
}

/// The streams of one generator: the first key word is the seed, the second the use, so that
/// the draws of a sample and its sensor noise never share a counter.
enum class RandomStream : std::uint64_t {
  sample_draw = 0x6879736572766f31,   ///< a Monte Carlo sample's parameters and noise seed
  sensor_noise = 0x6879736572766f32,  ///< a run's sensor noise, period by period
};

/// The words of counters (c0, c1, 0, 0), (c0, c1 + 1, 0, 0), … under (seed, stream), four a
/// call, in order: an endless sequence that is a pure function of (seed, stream, c0, c1).
class CounterStream {
 public:
  CounterStream(std::uint64_t seed, RandomStream stream, std::uint64_t c0,
                std::uint64_t c1 = 0) noexcept
      : CounterStream(PhiloxKey{seed, static_cast<std::uint64_t>(stream)}, c0, c1) {}
  CounterStream(const PhiloxKey& key, std::uint64_t c0, std::uint64_t c1 = 0) noexcept
      : key_(key), c0_(c0), c1_(c1) {}
  /// The stream of (key, c0) after the first `used` (0 … 4) words of its first block, `first` =
  /// philox4x64((c0, 0, 0, 0), key), which the caller has computed already.
  CounterStream(const PhiloxKey& key, std::uint64_t c0, const PhiloxCounter& first,
                int used) noexcept
      : key_(key), c0_(c0), c1_(1), block_(first), used_(used) {}

  std::uint64_t next() noexcept {
    if (used_ == 4) {
      block_ = philox4x64({c0_, c1_++, 0, 0}, key_);
      used_ = 0;
    }
    return block_[used_++];
  }
  /// Uniform on [0, 1): the top 53 bits of the next word, times 2⁻⁵³.
  double uniform() noexcept { return to_unit(next()); }

  static double to_unit(std::uint64_t w) noexcept {
    return static_cast<double>(w >> 11) * 0x1.0p-53;
  }

 private:
  PhiloxKey key_;
  std::uint64_t c0_, c1_;
  PhiloxCounter block_{};
  int used_ = 4;
};

/// The ziggurat's layer edges x_0 … x_256 and f(x_i); built once, the same on every platform
/// whose exp and log are glibc's.
struct ZigguratTable {
  static constexpr int kLayers = 256;
  static constexpr double kR = 3.6541528853610088;  ///< x_1, where the tail starts
  double v = 0;                                     ///< the area of each layer
  std::array<double, kLayers + 1> x{};
  std::array<double, kLayers + 1> f{};
};
const ZigguratTable& ziggurat_table() noexcept;

namespace detail {
/// The draws that are not inside a layer's rectangle: the wedge test and the tail.
double ziggurat_slow(const ZigguratTable& t, CounterStream& words, std::uint64_t w) noexcept;
}  // namespace detail

/// The ziggurat's fast path on word w: true and x = ±u x_i when x falls inside layer i's
/// rectangle (99 % of words); false when the wedge or tail must be tested (ziggurat_slow).
inline bool ziggurat_rectangle(const ZigguratTable& t, std::uint64_t w, double& x) noexcept {
  const auto i = static_cast<std::size_t>(w & 0xFF);
  const double r = CounterStream::to_unit(w) * t.x[i];
  if (!(r < t.x[i + 1])) [[unlikely]] {
    return false;
  }
  // The sign by bit 8 flipped into the sign bit, r ≥ 0 (bitwise −r when set): no branch on a
  // coin toss.
  x = std::bit_cast<double>(std::bit_cast<std::uint64_t>(r) ^ ((w & 0x100) << 55));
  return true;
}

/// A standard normal from the next words of `words`: one word 99 % of the time.
inline double standard_normal(const ZigguratTable& t, CounterStream& words) noexcept {
  const std::uint64_t w = words.next();
  double x;
  if (ziggurat_rectangle(t, w, x)) [[likely]] {
    return x;
  }
  return detail::ziggurat_slow(t, words, w);
}

namespace detail {
/// first_three_normals() once a word of block w (counter c0) falls outside its rectangle.
std::array<double, 3> first_three_normals_slow(const ZigguratTable& t, const PhiloxRoundKeys& keys,
                                               std::uint64_t c0, const PhiloxCounter& w) noexcept;
}  // namespace detail

/// The first three standard normals of the words of counter c0 under `keys`: what three
/// standard_normal calls on CounterStream(keys.key(), c0) give, bit for bit (tested), with the
/// block's round keys computed once and, when the three words fall in their rectangles, without
/// the stream's bookkeeping. Inline, so that the three values stay in registers: returned from a
/// call they go through memory as three 8-byte stores, which a caller's 16-byte load of two of
/// them (the compiler pairs the scaling by the deviations) cannot take from the store buffer
/// (a stall every period).
inline std::array<double, 3> first_three_normals(const ZigguratTable& t,
                                                 const PhiloxRoundKeys& keys,
                                                 std::uint64_t c0) noexcept {
  const PhiloxCounter w = philox4x64(PhiloxCounter{c0, 0, 0, 0}, keys);
  std::array<double, 3> z;
  if (ziggurat_rectangle(t, w[0], z[0]) && ziggurat_rectangle(t, w[1], z[1]) &&
      ziggurat_rectangle(t, w[2], z[2])) [[likely]] {
    return z;
  }
  return detail::first_three_normals_slow(t, keys, c0, w);
}

}  // namespace hyservo
