// Helpers shared by the built-in controllers (not installed).
#pragma once

#include <cmath>
#include <stdexcept>
#include <string>

#include "hyservo/core/fields.hpp"

namespace hyservo::detail {

inline void require_period(double period_s) {
  if (!(std::isfinite(period_s) && period_s > 0.0)) {
    throw std::invalid_argument("controller period_s = " + format_number(period_s) +
                                " is out of range: expected > 0");
  }
}

}  // namespace hyservo::detail
