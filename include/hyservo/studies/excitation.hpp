// Excitation signals for identifying a plant (`hyservo excite`, studies/identify.hpp): a valve
// command u_k held over each controller period, within ±amplitude, for an open-loop experiment.
//   prbs       a maximal-length pseudo-random binary sequence (a Fibonacci LFSR of the smallest
//              order (at most 24) whose period covers the record), ±a, each bit held
//              `clock_periods` periods: flat power up to about 0.44 / (clock_periods T_s);
//   multisine  Σ_m cos(2π m f_0 t + φ_m), m f_0 in [from_Hz, to_Hz] with f_0 = from_Hz and
//              Schroeder's phases φ_m = −π m (m − 1) / M (a low crest factor), scaled to peak a;
//   chirp      a sin(2π f_0 L (e^{t/L} − 1)), L = duration / ln(f_1 / f_0): an exponential sweep
//              from from_Hz to to_Hz.
// The design model has an integrator (x1 = ∫x2): an open-loop record drifts by about the mean of
// u over the record divided by θ2 per second; identify.hpp's excitation_excursion() says how far.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string_view>
#include <vector>

#include "hyservo/core/fields.hpp"

namespace hyservo {

enum class ExcitationKind : std::uint8_t { prbs, multisine, chirp };

struct ExcitationOptions {
  ExcitationKind kind = ExcitationKind::prbs;
  double amplitude_V = 0.05;  ///< a: |u| ≤ a
  double duration_s = 20.0;   ///< the record: rows at t = k T_s, k = 0 … duration / T_s
  int clock_periods = 4;      ///< prbs: controller periods per bit
  double from_Hz = 1.0;       ///< multisine, chirp: the lowest frequency
  double to_Hz = 300.0;       ///< multisine, chirp: the highest frequency
  std::uint64_t seed = 1;     ///< prbs: the register's start state (any value)
  /// Throws std::invalid_argument naming the first option out of range (the field table's
  /// ranges, then from_Hz < to_Hz ≤ 0.5 / T_s, a record of two bits or more and at most
  /// kMaxExcitationRows rows).
  void validate(double period_s) const;
};

inline constexpr std::string_view kExcitationKinds[] = {"prbs", "multisine", "chirp"};

/// The longest record, in rows: 2·10⁶ (400 s at 5 kHz). Its log with every column (17 digits a
/// number) stays under the 256 MiB that `hyservo identify` reads, and its columns in memory under
/// 80 MB.
inline constexpr std::size_t kMaxExcitationRows = 2'000'000;

/// The options as a field table (`hyservo excite`'s options and their validation).
inline constexpr Field<ExcitationOptions> kExcitationFields[] = {
    {{"signal", "", Range::closed(0, 2), kStructDefault, "the excitation: prbs, multisine or chirp",
      TuneScale::none, false, FieldKind::choice, kExcitationKinds},
     FieldAccess<ExcitationOptions>{
         [](const ExcitationOptions& o) noexcept { return static_cast<double>(o.kind); },
         [](ExcitationOptions& o, double v) noexcept { o.kind = static_cast<ExcitationKind>(v); }}},
    {{"amplitude_V", "V", Range::positive(), kStructDefault, "a, the largest |u|"},
     &ExcitationOptions::amplitude_V},
    {{"duration_s", "s", Range::left_open(0.0, 1e5), kStructDefault, "length of the record"},
     &ExcitationOptions::duration_s},
    {{"clock_periods", "", Range::closed(1, 1e6), kStructDefault,
      "prbs: controller periods each bit is held", TuneScale::none, false, FieldKind::integer},
     &ExcitationOptions::clock_periods},
    {{"from_Hz", "Hz", Range::positive(), kStructDefault, "multisine, chirp: the lowest frequency"},
     &ExcitationOptions::from_Hz},
    {{"to_Hz", "Hz", Range::positive(), kStructDefault, "multisine, chirp: the highest frequency"},
     &ExcitationOptions::to_Hz},
    {{"seed", "", Range::closed(0, 9.2e18), kStructDefault, "prbs: the register's start state",
      TuneScale::none, false, FieldKind::integer},
     &ExcitationOptions::seed},
};

/// u_k at t_k = k T_s, k = 0 … round(duration / T_s): the record's valve command.
std::vector<double> excitation_signal(const ExcitationOptions& o, double period_s);

/// The maximal-length sequence of the Fibonacci LFSR of `order` (2 … 24) started from `state`
/// (its low `order` bits; zero is replaced by 1): `count` bits, each 0 or 1. Its period is
/// 2^order − 1 (tests/test_excitation.cpp).
std::vector<std::uint8_t> lfsr_bits(int order, std::uint64_t state, std::size_t count);

}  // namespace hyservo
