#include "hyservo/rise.hpp"

#include <array>
#include <cmath>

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
  const double increment = period_s_ * (g.kr1 * g.k3 * z3 + g.beta * detail::sign(z3));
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

std::unique_ptr<ControllerLanes> RiseController::lanes(std::span<Controller* const> group) const {
  return lanes_of<RiseController>(group);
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
