#include "hyservo/rise.hpp"

#include <array>
#include <cmath>
#include <limits>
#include <vector>

#include "controller_util.hpp"
#include "hyservo/registry.hpp"

namespace hyservo {
namespace {
constexpr std::array<const char*, 1> kRiseInternals{"rise_integral_V"};
constexpr std::array<const char*, 2> kRiseAwInternals{"rise_aw_integral_V", "rise_aw_held"};
}  // namespace

void RiseGains::validate() const {
  validate_fields("rise gain", *this, kRiseGainFields);
}

RiseController::RiseController(const Theta& nominal, const RiseGains& gains, double period_s,
                               std::optional<double> hold_limit_V)
    : nominal_(nominal), gains_(gains), period_s_(period_s), hold_limit_V_(hold_limit_V) {
  gains_.validate();
  detail::require_period(period_s);
  if (hold_limit_V && !(std::isfinite(*hold_limit_V) && *hold_limit_V > 0.0)) {
    throw std::invalid_argument("rise_aw: u_sat_V = " + format_number(*hold_limit_V) +
                                " is out of range: expected > 0");
  }
}

void RiseController::reset() noexcept {
  integral_ = integral_out_ = z3_initial_ = 0.0;
  first_ = true;
  held_ = false;
}

double RiseController::step(const Measurement& y, const ReferenceSample& r) noexcept {
  const RiseGains& g = gains_;
  const double z3 = detail::unfiltered_z3(g.k1, g.k2, y, r);
  if (first_) {
    z3_initial_ = z3;
    first_ = false;
  }
  const double u = feedforward_V(nominal_, r) - g.kr1 * (z3 - z3_initial_) - integral_;
  integral_out_ = integral_;
  const double increment = period_s_ * (g.kr1 * g.k3 * z3 + detail::times_sign(g.beta, z3));
  // u = ... − I: a negative increment raises u, a positive one lowers it.
  held_ = hold_limit_V_ &&
          ((u > *hold_limit_V_ && increment < 0.0) || (u < -*hold_limit_V_ && increment > 0.0));
  if (!held_) integral_ += increment;
  return u;
}

std::span<const char* const> RiseController::internal_names() const noexcept {
  if (hold_limit_V_) return kRiseAwInternals;
  return kRiseInternals;
}

double RiseController::internal(std::size_t i) const noexcept {
  if (i == 1) return held_ ? 1.0 : 0.0;
  return integral_out_;
}

namespace detail {

// RISE's (and RISE-AW's) step() on two lanes (PairLanes): kr1 k3 formed once per pair; a lane
// without a hold limit has the limit +inf, which holds nothing, as step() without one.
struct RiseLaneLaw {
  struct Coefficients {
    Pair k1, k2, kr1, integral_gain /* kr1 k3 */, beta, period, hold_limit;
    Pair theta1, theta2, theta3;
  };
  static Coefficients coefficients(const RiseController& a, const RiseController& b) {
    const RiseGains& x = a.gains_;
    const RiseGains& y = b.gains_;
    const double none = std::numeric_limits<double>::infinity();
    return {Pair{x.k1, y.k1},
            Pair{x.k2, y.k2},
            Pair{x.kr1, y.kr1},
            Pair{x.kr1 * x.k3, y.kr1 * y.k3},
            Pair{x.beta, y.beta},
            Pair{a.period_s_, b.period_s_},
            Pair{a.hold_limit_V_.value_or(none), b.hold_limit_V_.value_or(none)},
            Pair{a.nominal_.theta1, b.nominal_.theta1},
            Pair{a.nominal_.theta2, b.nominal_.theta2},
            Pair{a.nominal_.theta3, b.nominal_.theta3}};
  }
  [[gnu::always_inline]] static Pair step(const Coefficients& c, RiseController& a,
                                          RiseController& b, const Measurement& ya,
                                          const Measurement& yb,
                                          const ReferenceSample& r) noexcept {
    const Pair zero = {0.0, 0.0};
    const Pair integral = {a.integral_, b.integral_};
    const Pair z3 = unfiltered_z3(c.k1, c.k2, ya, yb, r);
    const Pair z3_initial = {a.first_ ? z3[0] : a.z3_initial_, b.first_ ? z3[1] : b.z3_initial_};
    const Pair u =
        feedforward_V(c.theta1, c.theta2, c.theta3, r) - c.kr1 * (z3 - z3_initial) - integral;
    const Pair increment = c.period * (c.integral_gain * z3 + times_sign(c.beta, z3));
    const auto held =
        ((u > c.hold_limit) & (increment < zero)) | ((u < -c.hold_limit) & (increment > zero));
    const Pair next = select(held, integral, integral + increment);
    a.z3_initial_ = z3_initial[0];
    b.z3_initial_ = z3_initial[1];
    a.first_ = false;
    b.first_ = false;
    a.integral_out_ = integral[0];
    b.integral_out_ = integral[1];
    a.held_ = held[0] != 0;
    b.held_ = held[1] != 0;
    a.integral_ = next[0];
    b.integral_ = next[1];
    return u;
  }
};

}  // namespace detail

std::unique_ptr<ControllerLanes> RiseController::lanes(std::span<Controller* const> group) const {
  return detail::pair_lanes<RiseController, detail::RiseLaneLaw>(group);
}

namespace {

ControllerSpec rise_spec() {
  ControllerSpec spec;
  spec.name = std::string("rise");
  spec.label = std::string("RISE");
  spec.description =
      std::string("RISE of the paper's (24), corrected; no anti-windup, as the paper ran it");
  spec.fields = field_infos(kRiseGainFields);
  spec.make = [](const ControllerContext& c, GainValues v) -> std::unique_ptr<Controller> {
    return std::make_unique<RiseController>(
        c.nominal, from_field_values<RiseGains>(v, kRiseGainFields), c.period_s);
  };
  spec.order = 20;
  spec.color = std::string("#D55E00");  // Okabe-Ito vermillion
  spec.line_style = "--";               // dashed: SRISE shows through where they coincide
  return spec;
}

}  // namespace

HYSERVO_REGISTER_CONTROLLER(rise_spec);

}  // namespace hyservo
