#include "hyservo/studies/excitation.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

namespace hyservo {
namespace {

// The taps of a maximal-length Fibonacci LFSR of each order 2 … 24 (bit positions counted from
// 1, the order itself first: the feedback is the XOR of these bits), after Xilinx XAPP052's table.
struct Taps {
  int order;
  std::array<int, 4> bits;
};
constexpr Taps kTaps[] = {
    {2, {2, 1, 0, 0}},    {3, {3, 2, 0, 0}},    {4, {4, 3, 0, 0}},      {5, {5, 3, 0, 0}},
    {6, {6, 5, 0, 0}},    {7, {7, 6, 0, 0}},    {8, {8, 6, 5, 4}},      {9, {9, 5, 0, 0}},
    {10, {10, 7, 0, 0}},  {11, {11, 9, 0, 0}},  {12, {12, 6, 4, 1}},    {13, {13, 4, 3, 1}},
    {14, {14, 5, 3, 1}},  {15, {15, 14, 0, 0}}, {16, {16, 15, 13, 4}},  {17, {17, 14, 0, 0}},
    {18, {18, 11, 0, 0}}, {19, {19, 6, 2, 1}},  {20, {20, 17, 0, 0}},   {21, {21, 19, 0, 0}},
    {22, {22, 21, 0, 0}}, {23, {23, 18, 0, 0}}, {24, {24, 23, 22, 17}},
};

// A longer record repeats the order-24 sequence (16 777 215 bits): still a PRBS, periodic.
constexpr int kLongestOrder = 24;

std::size_t record_rows(const ExcitationOptions& o, double period_s) {
  return static_cast<std::size_t>(std::llround(o.duration_s / period_s)) + 1;
}

std::vector<double> prbs(const ExcitationOptions& o, std::size_t rows) {
  const std::size_t clock = static_cast<std::size_t>(o.clock_periods);
  const std::size_t bits_needed = (rows + clock - 1) / clock;
  int order = 2;
  while (order < kLongestOrder && (std::uint64_t{1} << order) - 1 < bits_needed) ++order;
  const std::vector<std::uint8_t> bits = lfsr_bits(order, o.seed, bits_needed);
  std::vector<double> u(rows);
  for (std::size_t k = 0; k < rows; ++k) u[k] = bits[k / clock] ? o.amplitude_V : -o.amplitude_V;
  return u;
}

std::vector<double> multisine(const ExcitationOptions& o, std::size_t rows, double period_s) {
  const auto m_count = static_cast<std::size_t>(std::floor(o.to_Hz / o.from_Hz + 1e-9));
  const double M = static_cast<double>(m_count);
  std::vector<double> u(rows, 0.0);
  for (std::size_t m = 1; m <= m_count; ++m) {
    const double md = static_cast<double>(m);
    const double phase = -std::numbers::pi * md * (md - 1.0) / M;
    const double w = 2.0 * std::numbers::pi * md * o.from_Hz;
    for (std::size_t k = 0; k < rows; ++k) {
      u[k] += std::cos(w * static_cast<double>(k) * period_s + phase);
    }
  }
  double peak = 0.0;
  for (const double v : u) peak = std::max(peak, std::fabs(v));
  for (double& v : u) v *= o.amplitude_V / peak;
  return u;
}

std::vector<double> chirp(const ExcitationOptions& o, std::size_t rows, double period_s) {
  const double L = o.duration_s / std::log(o.to_Hz / o.from_Hz);
  std::vector<double> u(rows);
  for (std::size_t k = 0; k < rows; ++k) {
    const double t = static_cast<double>(k) * period_s;
    u[k] = o.amplitude_V * std::sin(2.0 * std::numbers::pi * o.from_Hz * L * std::expm1(t / L));
  }
  return u;
}

}  // namespace

void ExcitationOptions::validate(double period_s) const {
  validate_fields("excitation", *this, kExcitationFields);
  if (!(period_s > 0.0)) throw std::invalid_argument("excitation: the period must be positive");
  if (!(duration_s / period_s < static_cast<double>(kMaxExcitationRows))) {
    throw std::invalid_argument(
        "excitation: duration_s = " + format_number(duration_s) + " s at the period " +
        format_number(period_s) + " s is more than " + std::to_string(kMaxExcitationRows) +
        " rows (" + format_number(static_cast<double>(kMaxExcitationRows) * period_s) +
        " s), the longest record: a log of it would be larger than hyservo identify reads");
  }
  const double nyquist = 0.5 / period_s;
  if (kind != ExcitationKind::prbs) {
    if (!(from_Hz < to_Hz)) {
      throw std::invalid_argument("excitation from_Hz = " + format_number(from_Hz) +
                                  " must be below to_Hz = " + format_number(to_Hz));
    }
    if (to_Hz > nyquist) {
      throw std::invalid_argument(
          "excitation to_Hz = " + format_number(to_Hz) +
          " is above the Nyquist frequency 0.5 / T_s = " + format_number(nyquist) + " Hz");
    }
    if (from_Hz * duration_s < 1.0) {
      throw std::invalid_argument(
          "excitation from_Hz = " + format_number(from_Hz) +
          " gives less than one cycle in duration_s = " + format_number(duration_s) + " s");
    }
  }
  if (kind == ExcitationKind::prbs &&
      record_rows(*this, period_s) < 2 * static_cast<std::size_t>(clock_periods)) {
    throw std::invalid_argument("excitation: duration_s = " + format_number(duration_s) +
                                " holds fewer than two bits of clock_periods = " +
                                std::to_string(clock_periods) + " periods");
  }
}

std::vector<std::uint8_t> lfsr_bits(int order, std::uint64_t state, std::size_t count) {
  const auto* taps = std::find_if(std::begin(kTaps), std::end(kTaps),
                                  [&](const Taps& t) { return t.order == order; });
  if (taps == std::end(kTaps)) {
    throw std::invalid_argument("lfsr_bits: order " + std::to_string(order) +
                                " is not in 2 ... 24");
  }
  const std::uint64_t mask = (std::uint64_t{1} << order) - 1;
  std::uint64_t r = state & mask;
  if (r == 0) r = 1;
  std::vector<std::uint8_t> out(count);
  for (std::size_t i = 0; i < count; ++i) {
    out[i] = static_cast<std::uint8_t>(r & 1U);
    std::uint64_t feedback = 0;
    for (const int b : taps->bits) {
      if (b > 0) feedback ^= (r >> (order - b)) & 1U;
    }
    r = ((r >> 1) | (feedback << (order - 1))) & mask;
  }
  return out;
}

std::vector<double> excitation_signal(const ExcitationOptions& o, double period_s) {
  o.validate(period_s);
  const std::size_t rows = record_rows(o, period_s);
  switch (o.kind) {
    case ExcitationKind::prbs:
      return prbs(o, rows);
    case ExcitationKind::multisine:
      return multisine(o, rows, period_s);
    case ExcitationKind::chirp:
      return chirp(o, rows, period_s);
  }
  return {};
}

}  // namespace hyservo
