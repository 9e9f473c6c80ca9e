// RISE of [21] as the paper's (24), corrected. Registered as "rise".
#pragma once

#include <optional>

#include "hyservo/controller.hpp"
#include "hyservo/fields.hpp"

namespace hyservo {

namespace detail {
struct RiseLaneLaw;  // steps two of them at once (src/rise.cpp)
}  // namespace detail

/// Gains of RISE (24), shared with SRISE where the names match.
struct RiseGains {
  double k1 = 50.0;    ///< 1/s
  double k2 = 100.0;   ///< 1/s
  double k3 = 50.0;    ///< 1/s
  double kr1 = 20.0;   ///< V/(m/s²), proportional gain on z3
  double beta = 0.05;  ///< V/s, sign gain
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
/// With `hold_limit_V` (registered as "rise_aw", src/rise_aw.cpp): the same law with
/// conditional integration (clamping) as anti-windup: the increment is skipped when
/// |u_k| > u_sat and it would push u further out (u_k > u_sat and I grows more negative, or
/// u_k < −u_sat and I grows), so I_{k+1} = I_k there. Where |u| never exceeds u_sat the two
/// are the same bit for bit.
class RiseController final : public Controller {
 public:
  RiseController(const Theta& nominal, const RiseGains& gains, double period_s,
                 std::optional<double> hold_limit_V = std::nullopt);
  const char* name() const noexcept override { return hold_limit_V_ ? "rise_aw" : "rise"; }
  void reset() noexcept override;
  double step(const Measurement& y, const ReferenceSample& r) noexcept override;
  std::span<const char* const> internal_names() const noexcept override;
  double internal(std::size_t i) const noexcept override;
  /// Several of them stepped together (ControllerLanes): two lanes at a time in one vector of
  /// two doubles, each lane step()'s arithmetic in its order, so bit for bit its numbers.
  std::unique_ptr<ControllerLanes> lanes(std::span<Controller* const> group) const override;

  const RiseGains& gains() const noexcept { return gains_; }
  /// ∫0^t [kr1 k3 z3 + β sign z3] dτ as used by the last output [V].
  double integral_V() const noexcept { return integral_out_; }
  /// Whether the last step held the integral (anti-windup active); always false for "rise".
  bool held() const noexcept { return held_; }

 private:
  friend struct detail::RiseLaneLaw;
  Theta nominal_;
  RiseGains gains_;
  double period_s_;
  std::optional<double> hold_limit_V_;
  double integral_ = 0.0, integral_out_ = 0.0;
  bool held_ = false;
  double z3_initial_ = 0.0;
  bool first_ = true;
};

}  // namespace hyservo
