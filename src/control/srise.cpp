#include "hyservo/control/srise.hpp"

#include <array>
#include <nlohmann/json.hpp>
#include <vector>

#include "controller_util.hpp"
#include "hyservo/control/bound.hpp"
#include "hyservo/control/srise_design.hpp"
#include "hyservo/registry.hpp"

namespace hyservo {
namespace {
constexpr std::array<const char*, 2> kSriseInternals{"tanh_zf", "tanh_v"};
}  // namespace

void SriseGains::validate() const {
  validate_fields("srise gain", *this, kSriseGainFields);
}

namespace {
SriseLaw<double>::Params srise_params(const Theta& n, const SriseGains& g, double period_s) {
  g.validate();
  detail::require_period(period_s);
  return {g.k1, g.k2, g.k3, g.kr1, g.kr2, g.beta, g.gamma1, n.theta1, n.theta2, n.theta3, period_s};
}
}  // namespace

SriseController::SriseController(const Theta& nominal, const SriseGains& gains, double period_s)
    : LawController(srise_params(nominal, gains, period_s), {}), gains_(gains) {}

std::span<const char* const> SriseController::internal_names() const noexcept {
  return kSriseInternals;
}

double SriseController::internal(std::size_t i) const noexcept {
  return i == 0 ? state().q_out : state().w_out;
}

namespace {

ControllerSpec srise_spec() {
  ControllerSpec spec;
  spec.name = std::string("srise");
  spec.label = std::string("SRISE");
  spec.description =
      "saturated RISE of the paper, (9) and (12): |u - u_a| <= gamma1 by construction";
  spec.fields = field_infos(kSriseGainFields);
  spec.make = [](const ControllerContext& c, GainValues v) -> std::unique_ptr<Controller> {
    return std::make_unique<SriseController>(
        c.nominal, from_field_values<SriseGains>(v, kSriseGainFields), c.period_s);
  };
  spec.check = [](const ControllerContext& c, GainValues v) -> std::optional<FieldProblem> {
    const SriseGains g = from_field_values<SriseGains>(v, kSriseGainFields);
    if (g.gamma1 > c.u_sat_V) {
      return FieldProblem{"gamma1", "expected <= simulation.u_sat_V = " + format_number(c.u_sat_V) +
                                        " V (|u_s| <= gamma1 is the bound (13))"};
    }
    return std::nullopt;
  };
  spec.design_margin = [](const ControllerContext& c, GainValues v) -> std::optional<double> {
    return lambda_20(c.nominal, from_field_values<SriseGains>(v, kSriseGainFields)).lambda_min;
  };
  spec.design_margin_name = std::string("lambda_min of Lambda (20)");
  spec.command_bound = [](const ControllerContext& c, GainValues v) -> std::optional<double> {
    const SriseGains g = from_field_values<SriseGains>(v, kSriseGainFields);
    return feedforward_bound(c.nominal, *c.trajectory, c.horizon_s, c.period_s, g.gamma1).u_bar_V;
  };
  spec.summary = [](const ControllerContext& c, GainValues v) {
    const SriseGains g = from_field_values<SriseGains>(v, kSriseGainFields);
    const FeedforwardBound b =
        feedforward_bound(c.nominal, *c.trajectory, c.horizon_s, c.period_s, g.gamma1);
    return nlohmann::json{{"bound13",
                           {{"u_bar_V", b.u_bar_V},
                            {"sum_of_suprema_V", b.sum_of_suprema_V},
                            {"max_abs_feedforward_V", b.max_abs_feedforward_V},
                            {"holds", b.u_bar_V <= c.u_sat_V}}}};
  };
  spec.order = 10;
  spec.color = std::string("#0072B2");  // Okabe-Ito blue
  spec.line_style = std::string("-");
  return spec;
}

}  // namespace

HYSERVO_REGISTER_CONTROLLER(srise_spec);

}  // namespace hyservo
