// RISE of [21] as the paper's (24), corrected. Registered as "rise".
#pragma once

#include <optional>

#include "hyservo/control/law.hpp"
#include "hyservo/core/fields.hpp"

namespace hyservo {

/// Gains of RISE (24), shared with SRISE where the names match. All required: RiseGains{} is all
/// zeros, which validate() refuses.
struct RiseGains {
  double k1 = 0.0;    ///< 1/s
  double k2 = 0.0;    ///< 1/s
  double k3 = 0.0;    ///< 1/s
  double kr1 = 0.0;   ///< V/(m/s²), proportional gain on z3
  double beta = 0.0;  ///< V/s, sign gain
  void validate() const;
};

/// [controllers.rise]: every gain required; kr1 and β follow the valve-gain factor.
inline constexpr Field<RiseGains> kRiseGainFields[] = {
    {{"k1", "1/s", Range::positive(), std::nullopt, "k1 of z2 = z1' + k1 z1", TuneScale::log},
     &RiseGains::k1},
    {{"k2", "1/s", Range::positive(), std::nullopt, "k2 of z3 = z2' + k2 z2", TuneScale::log},
     &RiseGains::k2},
    {{"k3", "1/s", Range::positive(), std::nullopt, "k3 of r = z3' + k3 z3", TuneScale::log},
     &RiseGains::k3},
    {{"kr1", "V*s^2/m", Range::positive(), std::nullopt,
      "kr1, proportional gain on z3 (scaled by the volt-gain factor)", TuneScale::log, true},
     &RiseGains::kr1},
    {{"beta", "V/s", Range::positive(), std::nullopt,
      "beta, sign gain of the integral (scaled by the volt-gain factor)", TuneScale::log, true},
     &RiseGains::beta}};

/// RISE of [21] as the paper's (24), in the corrected form of the misprints in
/// docs/paper-reproduction.md:
///   z2 = ż1 + k1 z1,  z3 = ż2 + k2 z2,  r = ż3 + k3 z3
///   u = u_a + u_s,  u_s = −kr1 (z3(t) − z3(0)) − ∫0^t [kr1 k3 z3 + β sign z3] dτ
/// so that u_s(0) = 0. z3(0) is the z3 of the first step after reset().
/// Discretisation: the integral by the explicit (left-rectangle) rule, I_{k+1} = I_k +
/// T_s [kr1 k3 z3_k + β sign z3_k]; u_k uses I_k. There is no anti-windup: the paper's RISE
/// "does not consider the effect from input saturation".
///
/// With `hold_limit_V` (registered as "rise_aw", src/control/rise_aw.cpp): the same law with
/// conditional integration (clamping) as anti-windup: the increment is skipped when
/// |u_k| > u_sat and it would push u further out (u_k > u_sat and I grows more negative, or
/// u_k < −u_sat and I grows), so I_{k+1} = I_k there. Where |u| never exceeds u_sat the two
/// are the same bit for bit.
/// Without a hold limit the law's is +∞, which holds nothing.
template <class T>
struct RiseLaw {
  struct Params {
    T k1, k2, k3, kr1, beta;   // RiseGains
    T theta1, theta2, theta3;  // the nominal model
    T period;                  // T_s [s]
    T hold_limit_V;            // u_sat of the conditional integration; +∞: none
    template <class F, class... S>
    static constexpr void each(F&& f, S&... s) {
      (f(s.k1...), f(s.k2...), f(s.k3...), f(s.kr1...), f(s.beta...), f(s.theta1...));
      (f(s.theta2...), f(s.theta3...), f(s.period...), f(s.hold_limit_V...));
    }
  };
  struct State {
    T integral, integral_out;  // I for the next output; the I the last output used
    T z3_initial;              // z3(0)
    T first;                   // 1 until the first step, then 0
    T held;                    // 1 where the last step held the integral, else 0
    template <class F, class... S>
    static constexpr void each(F&& f, S&... s) {
      (f(s.integral...), f(s.integral_out...), f(s.z3_initial...), f(s.first...), f(s.held...));
    }
  };

  /// Linearised about z = 0 (LawController::linearised), without β sign z3.
  static const char* leave_out_discontinuities(Params& p) noexcept {
    p.beta = T{};
    return "beta sign(z3)";
  }

  static T step(const Params& p, State& s, const MeasurementOf<T>& y,
                const ReferenceSample& r) noexcept {
    const T zero = law::splat<T>(0.0);
    const T z3 = unfiltered_z3<T>(p.k1, p.k2, y, r);
    s.z3_initial = law::select(s.first > zero, z3, s.z3_initial);
    s.first = zero;
    const T u =
        feedforward<T>(p.theta1, p.theta2, p.theta3, r) - p.kr1 * (z3 - s.z3_initial) - s.integral;
    s.integral_out = s.integral;
    const T increment = p.period * (p.kr1 * p.k3 * z3 + law::times_sign(p.beta, z3));
    // u = ... − I: a negative increment raises u, a positive one lowers it.
    const law::Mask<T> held = law::either(law::both(u > p.hold_limit_V, increment < zero),
                                          law::both(u<-p.hold_limit_V, increment> zero));
    s.held = law::one_where<T>(held);
    s.integral = law::select(held, s.integral, s.integral + increment);
    return u;
  }
};

class RiseController final : public LawController<RiseLaw> {
 public:
  RiseController(const Theta& nominal, const RiseGains& gains, double period_s,
                 std::optional<double> hold_limit_V = std::nullopt);
  const char* name() const noexcept override { return hold_limit_V_ ? "rise_aw" : "rise"; }
  std::span<const char* const> internal_names() const noexcept override;
  double internal(std::size_t i) const noexcept override;

  const RiseGains& gains() const noexcept { return gains_; }
  /// ∫0^t [kr1 k3 z3 + β sign z3] dτ as used by the last output [V].
  double integral_V() const noexcept { return state().integral_out; }
  /// Whether the last step held the integral (anti-windup active); always false for "rise".
  bool held() const noexcept { return state().held != 0.0; }

 private:
  RiseGains gains_;
  std::optional<double> hold_limit_V_;
};

}  // namespace hyservo
