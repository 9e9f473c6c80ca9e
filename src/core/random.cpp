#include "hyservo/core/random.hpp"

#include <cmath>
#include <numbers>

namespace hyservo {
namespace {

double gauss(double x) noexcept {
  return std::exp(-0.5 * x * x);
}

ZigguratTable build_table() noexcept {
  ZigguratTable t;
  constexpr int n = ZigguratTable::kLayers;
  const double r = ZigguratTable::kR;
  t.v = r * gauss(r) + std::sqrt(0.5 * std::numbers::pi) * std::erfc(r / std::numbers::sqrt2);
  t.x[0] = t.v / gauss(r);
  t.x[1] = r;
  for (int i = 1; i < n - 1; ++i) {
    const auto k = static_cast<std::size_t>(i);
    t.x[k + 1] = std::sqrt(-2.0 * std::log(t.v / t.x[k] + gauss(t.x[k])));
  }
  t.x[n] = 0.0;
  for (std::size_t k = 0; k <= static_cast<std::size_t>(n); ++k) t.f[k] = gauss(t.x[k]);
  return t;
}

}  // namespace

const ZigguratTable& ziggurat_table() noexcept {
  static const ZigguratTable table = build_table();
  return table;
}

namespace detail {

double ziggurat_slow(const ZigguratTable& t, CounterStream& words, std::uint64_t w) noexcept {
  for (;;) {
    const auto i = static_cast<std::size_t>(w & 0xFF);
    const bool negative = (w & 0x100) != 0;
    double x = CounterStream::to_unit(w) * t.x[i];
    if (x < t.x[i + 1]) return negative ? -x : x;
    if (i == 0) {  // the tail beyond r: 1 − U is in (0, 1], so the logarithms are finite
      double a = 0.0, b = 0.0;
      do {
        a = -std::log(1.0 - words.uniform()) / ZigguratTable::kR;
        b = -std::log(1.0 - words.uniform());
      } while (b + b <= a * a);
      x = ZigguratTable::kR + a;
      return negative ? -x : x;
    }
    const double y = t.f[i] + words.uniform() * (t.f[i + 1] - t.f[i]);
    if (y < gauss(x)) return negative ? -x : x;
    w = words.next();
  }
}

std::array<double, 3> first_three_normals_slow(const ZigguratTable& t, const PhiloxRoundKeys& keys,
                                               std::uint64_t c0, const PhiloxCounter& w) noexcept {
  std::array<double, 3> z{};
  std::size_t j = 0;
  while (j < z.size() && ziggurat_rectangle(t, w[j], z[j])) ++j;
  // Word j needs the wedge or tail test: from here on the stream, as standard_normal draws,
  // positioned after the j + 1 words used so far (one per draw before it).
  CounterStream words(keys.key(), c0, w, static_cast<int>(j) + 1);
  z[j] = ziggurat_slow(t, words, w[j]);
  for (++j; j < z.size(); ++j) z[j] = standard_normal(t, words);
  return z;
}

}  // namespace detail

}  // namespace hyservo
