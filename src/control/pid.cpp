#include "hyservo/control/pid.hpp"

#include <algorithm>
#include <array>
#include <nlohmann/json.hpp>
#include <vector>

#include "controller_util.hpp"
#include "hyservo/registry.hpp"

namespace hyservo {
namespace {
constexpr std::array<const char*, 1> kPidInternals{"pid_integral_V"};
}  // namespace

void PidGains::validate() const {
  validate_fields("pid gain", *this, kPidGainFields);
  if (ki > 0.0 && !(tracking_time_s > 0.0)) {
    throw std::invalid_argument("pid gain tracking_time_s = " + format_number(tracking_time_s) +
                                " is out of range: expected > 0 when ki > 0");
  }
  if (!(std::isfinite(u_limit_V) && u_limit_V > 0.0)) {
    throw std::invalid_argument("pid gain u_limit_V = " + format_number(u_limit_V) +
                                " is out of range: expected > 0");
  }
}

namespace {
PidLaw<double>::Params pid_params(const Theta& n, const PidGains& g, double period_s) {
  g.validate();
  detail::require_period(period_s);
  return {g.kp, g.ki, g.kd, g.tracking_time_s, g.u_limit_V, n.theta2, period_s};
}
}  // namespace

PidController::PidController(const Theta& nominal, const PidGains& gains, double period_s)
    : LawController(pid_params(nominal, gains, period_s), {}), gains_(gains) {}

std::span<const char* const> PidController::internal_names() const noexcept {
  return kPidInternals;
}

double PidController::internal(std::size_t /*i*/) const noexcept {
  return state().integral_out;
}

namespace {

PidGains pid_gains(const ControllerContext& c, GainValues v) {
  PidGains base;
  base.u_limit_V = c.u_sat_V;
  return from_field_values<PidGains>(v, kPidGainFields, base);
}

ControllerSpec pid_spec() {
  ControllerSpec spec;
  spec.name = std::string("pid");
  spec.label = std::string("PID");
  spec.description =
      "PID with velocity feedforward and back-calculation anti-windup (industrial baseline)";
  spec.fields = field_infos(kPidGainFields);
  spec.make = [](const ControllerContext& c, GainValues v) -> std::unique_ptr<Controller> {
    return std::make_unique<PidController>(c.nominal, pid_gains(c, v), c.period_s);
  };
  spec.check = [](const ControllerContext& c, GainValues v) -> std::optional<FieldProblem> {
    const PidGains g = pid_gains(c, v);
    if (g.ki > 0.0 && !(g.tracking_time_s > 0.0)) {
      return FieldProblem{"tracking_time_s",
                          "expected > 0 s when ki > 0 (the anti-windup's time constant)"};
    }
    return std::nullopt;
  };
  spec.summary = [](const ControllerContext& c, GainValues) {
    return nlohmann::json{{"gains", {{"u_limit_V", c.u_sat_V}}}};  // the limit it tracks
  };
  spec.order = 30;
  spec.color = std::string("#009E73");  // Okabe-Ito bluish green
  spec.line_style = std::string("-.");
  return spec;
}

}  // namespace

HYSERVO_REGISTER_CONTROLLER(pid_spec);

}  // namespace hyservo
