// Plausibility warnings: values a scenario accepts (each is inside its declared range) that are
// unlikely to be what the user meant, each with the key, the value and the reason. Not errors:
// the user may mean it; the command line prints them and `--strict` refuses the scenario.
//   - a reference beyond the end stops ([plant.end_stops]), or beyond a metre (a length in mm
//     written in metres?);
//   - a sample period whose Nyquist frequency π/T_s lies below the plant's fastest mode (ω_h, the
//     leakage pole, B/m) or the spool's natural frequency: the controller cannot see it;
//   - a disturbance force beyond the stall force A (P_s − P_r), which no pressure can hold;
//   - a reference faster than the valve can follow at u_sat: peak |ẋ1d| above u_sat / θ2, the
//     no-load speed of the design model (5) with the true plant's θ2 (θ2 ẋ1 = u at constant
//     speed); for the linear valve model, whose true plant (5) is.
// The reference and the force are looked at on the controller's periods over the horizon (at most
// kPlausibilitySamples of them, evenly spread).
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "hyservo/scenario/scenario.hpp"

namespace hyservo {

struct PlausibilityWarning {
  std::string key;     ///< the dotted key (or table) the value comes from
  std::string value;   ///< as a number with its unit
  std::string reason;  ///< why it looks wrong, with the numbers compared
  /// "KEY = VALUE: REASON"
  std::string text() const { return key + " = " + value + ": " + reason; }
};

inline constexpr std::size_t kPlausibilitySamples = 20000;

std::vector<PlausibilityWarning> plausibility_warnings(const Scenario& s);

}  // namespace hyservo
