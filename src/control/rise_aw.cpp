// RISE with anti-windup: the paper's RISE (24) with conditional integration (rise.hpp).
#include "hyservo/control/rise.hpp"
#include "hyservo/registry.hpp"

namespace hyservo {
namespace {

ControllerSpec rise_aw_spec() {
  ControllerSpec spec;
  spec.name = std::string("rise_aw");
  spec.label = std::string("RISE-AW");
  spec.description = std::string(
      "RISE of (24) with anti-windup: the integral held while |u| > u_sat and it pushes "
      "further (conditional integration)");
  spec.fields = field_infos(kRiseGainFields);
  spec.make = [](const ControllerContext& c, GainValues v) -> std::unique_ptr<Controller> {
    return std::make_unique<RiseController>(
        c.nominal, from_field_values<RiseGains>(v, kRiseGainFields), c.period_s, c.u_sat_V);
  };
  spec.order = 25;
  spec.color = std::string("#CC79A7");  // Okabe-Ito reddish purple
  spec.line_style = std::string(":");
  return spec;
}

}  // namespace

HYSERVO_REGISTER_CONTROLLER(rise_aw_spec);

}  // namespace hyservo
