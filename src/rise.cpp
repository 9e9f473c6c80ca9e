#include "hyservo/rise.hpp"

#include <array>

#include "controller_util.hpp"
#include "hyservo/registry.hpp"

namespace hyservo {
namespace {
constexpr std::array<const char*, 1> kRiseInternals{"rise_integral_V"};
}  // namespace

void RiseGains::validate() const {
  validate_fields("rise gain", *this, kRiseGainFields);
}

RiseController::RiseController(const Theta& nominal, const RiseGains& gains, double period_s)
    : nominal_(nominal), gains_(gains), period_s_(period_s) {
  gains_.validate();
  detail::require_period(period_s);
}

void RiseController::reset() noexcept {
  integral_ = integral_out_ = z3_initial_ = 0.0;
  first_ = true;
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
  integral_ += period_s_ * (g.kr1 * g.k3 * z3 + g.beta * detail::sign(z3));
  return u;
}

std::span<const char* const> RiseController::internal_names() const noexcept {
  return kRiseInternals;
}

double RiseController::internal(std::size_t /*i*/) const noexcept {
  return integral_out_;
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
  spec.color = std::string("#d62728");
  spec.line_style = "--";  // dashed: SRISE shows through where they coincide
  return spec;
}

}  // namespace

HYSERVO_REGISTER_CONTROLLER(rise_spec);

}  // namespace hyservo
