#include "hyservo/control/rise.hpp"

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

namespace {
RiseLaw<double>::Params rise_params(const Theta& n, const RiseGains& g, double period_s,
                                    std::optional<double> hold_limit_V) {
  g.validate();
  detail::require_period(period_s);
  if (hold_limit_V && !(std::isfinite(*hold_limit_V) && *hold_limit_V > 0.0)) {
    throw std::invalid_argument("rise_aw: u_sat_V = " + format_number(*hold_limit_V) +
                                " is out of range: expected > 0");
  }
  return {g.k1,     g.k2,
          g.k3,     g.kr1,
          g.beta,   n.theta1,
          n.theta2, n.theta3,
          period_s, hold_limit_V.value_or(std::numeric_limits<double>::infinity())};
}
constexpr RiseLaw<double>::State kRiseInitial{0.0, 0.0, 0.0, 1.0, 0.0};
}  // namespace

RiseController::RiseController(const Theta& nominal, const RiseGains& gains, double period_s,
                               std::optional<double> hold_limit_V)
    : LawController(rise_params(nominal, gains, period_s, hold_limit_V), kRiseInitial),
      gains_(gains),
      hold_limit_V_(hold_limit_V) {}

std::span<const char* const> RiseController::internal_names() const noexcept {
  if (hold_limit_V_) return kRiseAwInternals;
  return kRiseInternals;
}

double RiseController::internal(std::size_t i) const noexcept {
  if (i == 1) return state().held;
  return state().integral_out;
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
