// The counter-based generator against its published known answers, its streams as pure
// functions of (seed, stream, counter), and the ziggurat's Gaussians against the normal law; the
// FNV-1a digest against its reference values.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>
#include <vector>

#include "hyservo/core/hash.hpp"
#include "hyservo/core/random.hpp"
#include "hyservo/engine/simulator.hpp"

using namespace hyservo;

namespace {

// Random123's kat_vectors for philox4x64 with 10 rounds: counter, key, result.
struct Kat {
  PhiloxCounter counter;
  PhiloxKey key;
  PhiloxCounter result;
};
constexpr std::uint64_t kOnes = ~std::uint64_t{0};
const Kat kKats[] = {
    {{0, 0, 0, 0},
     {0, 0},
     {0x16554d9eca36314c, 0xdb20fe9d672d0fdc, 0xd7e772cee186176b, 0x7e68b68aec7ba23b}},
    {{kOnes, kOnes, kOnes, kOnes},
     {kOnes, kOnes},
     {0x87b092c3013fe90b, 0x438c3c67be8d0224, 0x9cc7d7c69cd777b6, 0xa09caebf594f0ba0}},
    {{0x243f6a8885a308d3, 0x13198a2e03707344, 0xa4093822299f31d0, 0x082efa98ec4e6c89},
     {0x452821e638d01377, 0xbe5466cf34e90c6c},
     {0xa528f45403e61d95, 0x38c72dbd566e9788, 0xa5a1610e72fd18b5, 0x57bd43b5e52b7fe6}},
};

double normal_cdf(double x) {
  return 0.5 * std::erfc(-x / std::numbers::sqrt2);
}

std::vector<double> normals(std::uint64_t seed, std::size_t count) {
  const ZigguratTable& t = ziggurat_table();
  std::vector<double> out;
  out.reserve(count);
  CounterStream words(seed, RandomStream::sensor_noise, 0);
  for (std::size_t i = 0; i < count; ++i) out.push_back(standard_normal(t, words));
  return out;
}

}  // namespace

// FNV-1a 64 of "", "a" and "foobar" as its authors publish them; bytes above 0x7f as unsigned.
TEST(Fnv1a, MatchesTheReferenceValues) {
  static_assert(Fnv1a().value() == 0xcbf29ce484222325ULL);
  EXPECT_EQ(Fnv1a().add("a").value(), 0xaf63dc4c8601ec8cULL);
  EXPECT_EQ(Fnv1a().add("foobar").value(), 0x85944171f73967e8ULL);
  EXPECT_EQ(Fnv1a().add("foo").add("bar").value(), Fnv1a().add("foobar").value());
  EXPECT_EQ(Fnv1a().add("\xff").value(), Fnv1a().add_byte(0xffU).value());
}

TEST(Philox, MatchesTheRandom123KnownAnswers) {
  for (const Kat& k : kKats) EXPECT_EQ(philox4x64(k.counter, k.key), k.result);
}

TEST(Philox, StreamIsAPureFunctionOfSeedStreamAndCounter) {
  CounterStream a(42, RandomStream::sensor_noise, 7);
  std::vector<std::uint64_t> first;
  for (int i = 0; i < 10; ++i) first.push_back(a.next());
  // Word j of counter (c0, c1) is word j % 4 of philox4x64({c0, c1 + j / 4, 0, 0}, key).
  const PhiloxKey key{42, static_cast<std::uint64_t>(RandomStream::sensor_noise)};
  for (std::size_t j = 0; j < first.size(); ++j) {
    EXPECT_EQ(first[j], philox4x64({7, j / 4, 0, 0}, key)[j % 4]);
  }
  // A stream resumed from its first block after `used` words goes on with the same words.
  for (int used = 0; used <= 4; ++used) {
    CounterStream resumed(key, 7, philox4x64({7, 0, 0, 0}, key), used);
    for (std::size_t j = static_cast<std::size_t>(used); j < first.size(); ++j) {
      EXPECT_EQ(resumed.next(), first[j]) << "after " << used << " words, word " << j;
    }
  }
  CounterStream other_stream(42, RandomStream::sample_draw, 7);
  CounterStream other_counter(42, RandomStream::sensor_noise, 8);
  EXPECT_NE(other_stream.next(), first[0]);
  EXPECT_NE(other_counter.next(), first[0]);
  // Uniforms lie in [0, 1) and take the top 53 bits.
  EXPECT_EQ(CounterStream::to_unit(0), 0.0);
  EXPECT_EQ(CounterStream::to_unit(kOnes), 1.0 - 0x1.0p-53);
}

TEST(Philox, RoundKeysGiveTheSameBlocks) {
  for (const Kat& k : kKats) EXPECT_EQ(philox4x64(k.counter, philox_round_keys(k.key)), k.result);
  const PhiloxRoundKeys keys = philox_round_keys({5, 6});
  EXPECT_EQ(keys.key(), (PhiloxKey{5, 6}));
  EXPECT_EQ(keys.round[9][0], 5 + 9 * detail::kPhiloxW0);
  EXPECT_EQ(keys.round[9][1], 6 + 9 * detail::kPhiloxW1);
}

// A period's noise drawn through first_three_normals is the three standard_normal draws of its
// counter's stream, bit for bit, over enough counters that every path is taken: the wedge and
// tail tests of the first, second and third word (each about 1 % of words).
TEST(Ziggurat, FirstThreeNormalsAreTheStreamsFirstThree) {
  const ZigguratTable& t = ziggurat_table();
  const PhiloxRoundKeys keys =
      philox_round_keys({77, static_cast<std::uint64_t>(RandomStream::sensor_noise)});
  std::array<int, 3> slow{};
  for (std::uint64_t k = 0; k < 60000; ++k) {
    CounterStream words(77, RandomStream::sensor_noise, k);
    CounterStream peek = words;
    std::array<double, 3> expected{};
    for (std::size_t j = 0; j < 3; ++j) {
      double x;
      if (!ziggurat_rectangle(t, peek.next(), x)) ++slow[j];
      expected[j] = standard_normal(t, words);
      peek = words;
    }
    const std::array<double, 3> got = first_three_normals(t, keys, k);
    for (std::size_t j = 0; j < 3; ++j) {
      ASSERT_EQ(std::bit_cast<std::uint64_t>(got[j]), std::bit_cast<std::uint64_t>(expected[j]))
          << "counter " << k << ", draw " << j;
    }
  }
  for (const int n : slow) EXPECT_GT(n, 100);
  // The sensor model's noise is these three times the standard deviations.
  SensorModel s;
  s.seed = 77;
  s.position_noise_m = 2.0;
  s.velocity_noise_m_per_s = 3.0;
  s.acceleration_noise_m_per_s2 = 5.0;
  const std::array<double, 3> z = first_three_normals(t, keys, 12);
  EXPECT_EQ(s.noise(t, 12), (std::array<double, 3>{2.0 * z[0], 3.0 * z[1], 5.0 * z[2]}));
  EXPECT_EQ(s.noise(t, s.noise_keys(), 12), s.noise(t, 12));
}

TEST(Ziggurat, TableClosesAtTheTop) {
  // Every layer has the area v; the top one, [0, x_255] x [f(x_255), 1], closes the
  // recursion only if r is the right root: its area equals v to 1e-12 relative.
  const ZigguratTable& t = ziggurat_table();
  EXPECT_NEAR(t.x[255] * (1.0 - t.f[255]) / t.v, 1.0, 1e-12);
  // Layer 0 is the rectangle [0, r] x [0, f(r)] and the tail: its notional width x_0 = v/f(r).
  EXPECT_NEAR(t.x[0] * t.f[1], t.v, 1e-15);
  for (int i = 0; i < ZigguratTable::kLayers; ++i) {
    EXPECT_GT(t.x[static_cast<std::size_t>(i)], t.x[static_cast<std::size_t>(i) + 1]);
  }
}

TEST(Ziggurat, MomentsAreThoseOfTheStandardNormal) {
  const std::size_t n = 2'000'000;
  const std::vector<double> x = normals(1, n);
  double m1 = 0, m2 = 0, m3 = 0, m4 = 0;
  for (const double v : x) {
    m1 += v;
    m2 += v * v;
    m3 += v * v * v;
    m4 += v * v * v * v;
  }
  const double dn = static_cast<double>(n);
  m1 /= dn, m2 /= dn, m3 /= dn, m4 /= dn;
  // Within five standard errors: sd of the sample moments are sqrt(1/n), sqrt(2/n),
  // sqrt(15/n), sqrt(96/n).
  EXPECT_NEAR(m1, 0.0, 5.0 * std::sqrt(1.0 / dn));
  EXPECT_NEAR(m2, 1.0, 5.0 * std::sqrt(2.0 / dn));
  EXPECT_NEAR(m3, 0.0, 5.0 * std::sqrt(15.0 / dn));
  EXPECT_NEAR(m4, 3.0, 5.0 * std::sqrt(96.0 / dn));
}

TEST(Ziggurat, DistributionPassesKolmogorovSmirnovAndTails) {
  const std::size_t n = 1'000'000;
  std::vector<double> x = normals(2, n);
  std::sort(x.begin(), x.end());
  double d = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const double f = normal_cdf(x[i]);
    d = std::max({d, static_cast<double>(i + 1) / static_cast<double>(n) - f,
                  f - static_cast<double>(i) / static_cast<double>(n)});
  }
  // The 0.1 % critical value of the KS statistic is 1.95 / sqrt(n).
  EXPECT_LT(d * std::sqrt(static_cast<double>(n)), 1.95);
  // The tail sampler (beyond r) and the wedges: the fraction beyond each bound against
  // 2 (1 − Φ(b)), within five binomial standard deviations.
  for (const double b : {1.0, 2.0, 3.0, ZigguratTable::kR, 4.0}) {
    const auto beyond =
        std::count_if(x.begin(), x.end(), [&](double v) { return std::abs(v) > b; });
    const double p = std::erfc(b / std::numbers::sqrt2);
    const double dn = static_cast<double>(n);
    EXPECT_NEAR(static_cast<double>(beyond) / dn, p, 5.0 * std::sqrt(p * (1 - p) / dn)) << b;
  }
}

TEST(Ziggurat, DrawsTheSameNumbersForTheSameSeed) {
  EXPECT_EQ(normals(9, 1000), normals(9, 1000));
  EXPECT_NE(normals(9, 10), normals(10, 10));
}

TEST(Sensors, InlineRoundingIsStdRoundBitwise) {
  std::vector<double> xs{0.0,
                         -0.0,
                         0.3,
                         -0.3,
                         0.5,
                         -0.5,
                         1.5,
                         -1.5,
                         2.5,
                         2.49999999999999956,
                         -2.49999999999999956,
                         0x1.0p52 - 0.5,
                         0x1.0p52,
                         -0x1.0p52 + 0.5,
                         0x1.0p53 + 2.0,
                         1e300,
                         -1e300,
                         std::numeric_limits<double>::infinity(),
                         -std::numeric_limits<double>::infinity(),
                         4.9e-324,
                         -4.9e-324,
                         0x1.fffffffffffffp-2,  // 0.5 - 2^-54: the largest below a half
                         -0x1.fffffffffffffp-2,
                         0x1.0000000000001p-1,  // 0.5 + 2^-53
                         1.5 - 0x1p-52,
                         2.5 - 0x1p-51,
                         0x1.0p51 + 0.5,  // ulp 0.5: ties at the top of the range
                         0x1.0p52 - 0.5,
                         -(0x1.0p52 - 0.5),
                         0x1.0p52 - 1.0,
                         0x1.0p50 + 0.25,
                         0x1.0p50 + 0.75};
  CounterStream words(3, RandomStream::sensor_noise, 0);
  for (int i = 0; i < 100000; ++i) {
    const double scale = std::ldexp(1.0, static_cast<int>(words.next() % 120) - 60);
    xs.push_back((words.uniform() - 0.5) * scale);
    xs.push_back(std::floor(words.uniform() * 1e6) + 0.5);  // exact ties
  }
  for (const double x : xs) {
    const double a = detail::round_half_away(x), b = std::round(x);
    EXPECT_EQ(std::signbit(a), std::signbit(b)) << x;
    EXPECT_EQ(a, b) << x;
  }
  EXPECT_TRUE(std::isnan(detail::round_half_away(std::nan(""))));
}

// The closed loop's one-test finiteness check of a state finds each non-finite component.
TEST(Sensors, AllFiniteFindsEveryNonFiniteComponent) {
  constexpr double inf = std::numeric_limits<double>::infinity();
  constexpr double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_TRUE(detail::all_finite(std::array<double, 3>{0.0, -0.0, 1e308}));
  EXPECT_TRUE(detail::all_finite(std::array<double, 4>{-1e308, 5e-324, 1.0, -2.0}));
  for (const double bad : {inf, -inf, nan, -nan}) {
    for (std::size_t i = 0; i < 3; ++i) {
      std::array<double, 3> x{1.0, -1e308, 1e308};
      x[i] = bad;
      EXPECT_FALSE(detail::all_finite(x)) << "component " << i << " = " << bad;
    }
  }
}
