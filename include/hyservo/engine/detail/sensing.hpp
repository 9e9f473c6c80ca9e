// What every period of a closed or open loop does with a plant's state before and after the
// controller: the measurement (with the sensor model), the finiteness test of a new state, and the
// force's stage times. Used by the period loop (period_loop.hpp) and the plant alone
// (open_loop_run.hpp).
#pragma once

#include <array>
#include <cmath>
#include <cstddef>
#include <utility>

#include "hyservo/control/controller.hpp"
#include "hyservo/engine/simulation_config.hpp"
#include "hyservo/model/plant.hpp"

namespace hyservo::detail {
/// std::round(x), inline and without branches on the value (the sensors round three times a
/// period, and the fraction of a noisy value is a coin toss for a branch predictor): x plus
/// (½ − 2⁻⁵⁴) with the sign of x, truncated by conversion to an integer, the sign of x kept
/// (−0.3 gives −0.0 as std::round does). The sum reaches the next integer exactly when the
/// fraction is at least ½ (at 0.5 itself by the tie to even of 1 − 2⁻⁵⁴), and stays below it
/// otherwise. From 2⁵² on every double is an integer; NaN and infinities pass through. Done on
/// |x| (the sum and the truncation are symmetric in the sign), the sign put back at the end.
inline double round_half_away(double x) noexcept {
  const double magnitude = std::fabs(x);
  if (!(magnitude < 0x1.0p52)) return x;
  const double shifted = magnitude + 0x1.fffffffffffffp-2;
  return std::copysign(static_cast<double>(static_cast<long long>(shifted)), x);
}

/// What the controller measures at a state, before the sensor model: y, ẏ, the acceleration
/// x3 as configured, the pressures, and the previous period's limited input.
inline Measurement measurement_of(const PlantOutputs& out, double x3, double u_applied) noexcept {
  Measurement m{out.state.y_m, out.state.v_m_per_s, x3};
  m.pL_Pa = out.state.pL_Pa;
  m.p1_Pa = out.p1_Pa;
  m.p2_Pa = out.p2_Pa;
  m.u_applied_V = u_applied;
  return m;
}

/// The sensor model of simulator.hpp on a measurement: the period's noise n added to x1, x2, x3,
/// each then quantised to its resolution (none where it is 0).
inline void apply_sensors(const SensorModel& s, const std::array<double, 3>& n,
                          Measurement& m) noexcept {
  auto quantise = [](double v, double q) { return q > 0.0 ? q * round_half_away(v / q) : v; };
  m.x1_m = quantise(m.x1_m + n[0], s.position_resolution_m);
  m.x2_m_per_s = quantise(m.x2_m_per_s + n[1], s.velocity_resolution_m_per_s);
  m.x3_m_per_s2 = quantise(m.x3_m_per_s2 + n[2], s.acceleration_resolution_m_per_s2);
}

/// What a loop does with a sensor model each period: nothing (ideal), quantise without noise
/// (apply_noise_free_sensors), or draw the noise and apply it.
enum class SensorKind { exact, quantising, noisy };
inline SensorKind sensor_kind(const SensorModel& s) noexcept {
  return s.ideal()        ? SensorKind::exact
         : s.noise_free() ? SensorKind::quantising
                          : SensorKind::noisy;
}

/// Whether adding a zero (±0.0) to x may change its bits: for −0.0 (−0.0 + +0.0 = +0.0) and NaN (a
/// signalling one comes out quiet); every other x, the infinities included, is x + ±0.0 bit for
/// bit under the default rounding.
inline bool zero_may_change(double x) noexcept {
  return std::isnan(x) || (x == 0.0 && std::signbit(x));
}

/// apply_sensors() for sensors without noise (SensorModel::noise_free: every deviation 0), the
/// period's noise taken from `noise()` only where it can change a bit. Their noise 0·z = ±0.0
/// leaves every channel as it is unless it reads −0.0 or NaN (zero_may_change), so they quantise
/// alone and draw the noise only for such a measurement (then apply_sensors() with it, for the
/// same bits): a quantisation-only sensor model costs no random draws.
template <class NoiseOfPeriod>
inline void apply_noise_free_sensors(const SensorModel& s, NoiseOfPeriod&& noise,
                                     Measurement& m) noexcept {
  if (zero_may_change(m.x1_m) || zero_may_change(m.x2_m_per_s) || zero_may_change(m.x3_m_per_s2))
      [[unlikely]] {
    apply_sensors(s, noise(), m);
    return;
  }
  apply_sensors(s, {-0.0, -0.0, -0.0}, m);  // x + −0.0 is x for every x
}

/// Whether every component of a state is finite, in one test instead of one per component: x − x
/// is +0 for a finite x and NaN for ±∞ and NaN, so their sum is NaN exactly when one is not.
template <std::size_t N>
inline bool all_finite(const std::array<double, N>& x) noexcept {
  static_assert(N > 0);
  double sum = x[0] - x[0];
  for (std::size_t i = 1; i < N; ++i) sum += x[i] - x[i];
  return !std::isnan(sum);
}

/// Whether period [t, t + T_s] meets the force's support [first, second] (else f = 0 at all its
/// stage times and the period skips the force terms).
inline bool period_meets_support(double t, double period_s,
                                 const std::pair<double, double>& support) noexcept {
  return t + period_s >= support.first && t <= support.second;
}

/// The stage times of period k at which a period's force is taken: t_k + j h/2, j = 0 … 2n, with
/// j = 2n exactly t_{k+1} = (k + 1) T_s (as precompute_inputs() has them).
inline double stage_time(long k, std::size_t j, std::size_t last, double period_s,
                         double h) noexcept {
  const double t = static_cast<double>(k) * period_s;
  return j == 0      ? t
         : j == last ? static_cast<double>(k + 1) * period_s
                     : t + 0.5 * h * static_cast<double>(j);
}
}  // namespace hyservo::detail
