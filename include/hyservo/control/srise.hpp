// Saturated RISE (SRISE), the paper's controller: (9), (12). Registered as "srise".
#pragma once

#include <optional>

#include "hyservo/control/law.hpp"
#include "hyservo/core/fields.hpp"

namespace hyservo {

/// Gains of SRISE, named as in (9) and (12). All must be > 0 (Theorem 1) and all are required:
/// SriseGains{} is all zeros, which validate() refuses.
struct SriseGains {
  double k1 = 0.0;      ///< 1/s, z2 = ż1 + k1 z1
  double k2 = 0.0;      ///< 1/s, z3 = ż2 + k2 z2 + tanh z_f
  double k3 = 0.0;      ///< 1/s, r = ż3 + k3 z3
  double kr1 = 0.0;     ///< couples z3 into z_f and v
  double kr2 = 0.0;     ///< 1/s, decay of tanh z_f
  double beta = 0.0;    ///< β, the sign gain in v̇
  double gamma1 = 0.0;  ///< V, bound of the robust term: |u_s| ≤ γ1
  /// Throws std::invalid_argument naming the first gain that is not finite and > 0.
  void validate() const;
};

/// [controllers.srise]: every gain required. kr1 and β turn errors into volts and follow the
/// valve-gain factor (volt_gain); the tuner moves every gain, γ1 within [0.05 u_sat, u_sat].
inline constexpr Field<SriseGains> kSriseGainFields[] = {
    {{"k1", "1/s", Range::positive(), std::nullopt, "k1 of z2 = z1' + k1 z1", TuneScale::log},
     &SriseGains::k1},
    {{"k2", "1/s", Range::positive(), std::nullopt, "k2 of z3 = z2' + k2 z2 + tanh z_f",
      TuneScale::log},
     &SriseGains::k2},
    {{"k3", "1/s", Range::positive(), std::nullopt, "k3 of r = z3' + k3 z3", TuneScale::log},
     &SriseGains::k3},
    {{"kr1", "s^2/m", Range::positive(), std::nullopt,
      "kr1, couples z3 into tanh z_f and tanh v (scaled by the volt-gain factor)", TuneScale::log,
      true},
     &SriseGains::kr1},
    {{"kr2", "1/s", Range::positive(), std::nullopt, "kr2, decay rate of tanh z_f", TuneScale::log},
     &SriseGains::kr2},
    {{"beta", "1/s", Range::positive(), std::nullopt,
      "beta, the sign gain of v' (scaled by the volt-gain factor)", TuneScale::log, true},
     &SriseGains::beta},
    {{"gamma1", "V", Range::positive(), std::nullopt,
      "gamma1, bound of the robust term |u - u_a| <= gamma1; at most simulation.u_sat_V",
      TuneScale::up_to_u_sat},
     &SriseGains::gamma1}};

/// Saturated RISE, (9) and (12):
///   z1 = x1 − x1d,  z2 = ż1 + k1 z1,  z3 = ż2 + k2 z2 + tanh z_f
///   ż_f = cosh²(z_f) [−γ1 kr1 z3 − kr2 tanh z_f]
///   u = u_a + γ1 tanh v,  v̇ = cosh²(v) [−kr1 k3 z3 − β sign z3]
///
/// Implementation in tanh coordinates, q = tanh z_f and w = tanh v. Since d tanh(x)/dt =
/// ẋ / cosh²(x), the cosh² factors cancel exactly:
///   q̇ = −γ1 kr1 z3 − kr2 q,   ẇ = −kr1 k3 z3 − β sign z3,   u = u_a + γ1 w.
/// Nothing overflows, and z3 and u need only q and w. z2 and ż2 use the measured x2, x3:
/// ż1 = x2 − ẋ1d, z̈1 = x3 − ẍ1d.
///
/// Discretisation at the controller period T_s: explicit (forward) Euler. The output of sample
/// k uses q_k, w_k; then q_{k+1} = q_k + T_s q̇_k and w_{k+1} = w_k + T_s ẇ_k (outputs before
/// updates, as a discrete S-function computes mdlOutputs before mdlUpdate). First order in
/// T_s (tested by halving the period).
///
/// |w| → 1: in continuous time v escapes to ±∞ in finite time if ẇ keeps its sign, and w = tanh v
/// cannot pass ±1. The discrete update is therefore projected onto [−1, 1]: at w = ±1 the
/// integrator holds (v = ±∞) until ẇ points back inside, where it resumes at once. The same
/// projection applies to q. So |u − u_a| ≤ γ1 holds at every sample, which is the bound (13).
/// `projected` counts the periods at which either projection was active.
template <class T>
struct SriseLaw {
  struct Params {
    T k1, k2, k3, kr1, kr2, beta, gamma1;  // SriseGains
    T theta1, theta2, theta3;              // the nominal model
    T period;                              // T_s [s]
    template <class F, class... S>
    static constexpr void each(F&& f, S&... s) {
      (f(s.k1...), f(s.k2...), f(s.k3...), f(s.kr1...), f(s.kr2...), f(s.beta...));
      (f(s.gamma1...), f(s.theta1...), f(s.theta2...), f(s.theta3...), f(s.period...));
    }
  };
  struct State {
    T q, w;          // tanh z_f and tanh v for the next output
    T q_out, w_out;  // the values the last output used
    T z3;            // of the last output
    T projected;     // periods at which a projection was active
    template <class F, class... S>
    static constexpr void each(F&& f, S&... s) {
      (f(s.q...), f(s.w...), f(s.q_out...), f(s.w_out...), f(s.z3...), f(s.projected...));
    }
  };

  /// Linearised about z = 0 (LawController::linearised), without β sign z3.
  static const char* leave_out_discontinuities(Params& p) noexcept {
    p.beta = T{};
    return "beta sign(z3)";
  }

  static T step(const Params& p, State& s, const MeasurementOf<T>& y,
                const ReferenceSample& r) noexcept {
    const T z3 = unfiltered_z3<T>(p.k1, p.k2, y, r) + s.q;
    const T u = feedforward<T>(p.theta1, p.theta2, p.theta3, r) + p.gamma1 * s.w;
    s.q_out = s.q;
    s.w_out = s.w;
    s.z3 = z3;
    s.q += p.period * (-p.gamma1 * p.kr1 * z3 - p.kr2 * s.q);
    s.w += p.period * (-p.kr1 * p.k3 * z3 - law::times_sign(p.beta, z3));
    s.projected += law::one_where<T>(law::either(law::project_unit(s.q), law::project_unit(s.w)));
    return u;
  }
};

/// SRISE (SriseLaw) for a nominal model, gains and period, checked at construction.
class SriseController final : public LawController<SriseLaw> {
 public:
  SriseController(const Theta& nominal, const SriseGains& gains, double period_s);
  const char* name() const noexcept override { return "srise"; }
  std::span<const char* const> internal_names() const noexcept override;
  double internal(std::size_t i) const noexcept override;

  const SriseGains& gains() const noexcept { return gains_; }
  double tanh_zf() const noexcept { return state().q_out; }
  double tanh_v() const noexcept { return state().w_out; }
  /// z3 of the last step.
  double z3() const noexcept { return state().z3; }
  long saturated_internal_steps() const noexcept { return static_cast<long>(state().projected); }

 private:
  SriseGains gains_;
};

}  // namespace hyservo
