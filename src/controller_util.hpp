// Helpers shared by the built-in controllers (not installed).
#pragma once

#include <cmath>
#include <stdexcept>
#include <string>

#include "hyservo/controller.hpp"
#include "hyservo/fields.hpp"

namespace hyservo::detail {

inline void require_period(double period_s) {
  if (!(std::isfinite(period_s) && period_s > 0.0)) {
    throw std::invalid_argument("controller period_s = " + format_number(period_s) +
                                " is out of range: expected > 0");
  }
}

// Without branches: under sensor noise the sign of an error is a coin toss for the predictor.
constexpr double sign(double x) noexcept {
  return static_cast<double>(x > 0.0) - static_cast<double>(x < 0.0);
}

// Projection of a tanh coordinate onto [−1, 1]; returns true when it was active.
inline bool project_unit(double& x) noexcept {
  if (x > 1.0) {
    x = 1.0;
    return true;
  }
  if (x < -1.0) {
    x = -1.0;
    return true;
  }
  return false;
}

// ż2 + k2 z2 from the measured states and the reference (z3 without SRISE's filter term; RISE's
// z3), shared by SRISE and RISE.
inline double unfiltered_z3(double k1, double k2, const Measurement& y,
                            const ReferenceSample& r) noexcept {
  const double z1 = y.x1_m - r.x_m;
  const double dz1 = y.x2_m_per_s - r.v_m_per_s;
  const double ddz1 = y.x3_m_per_s2 - r.a_m_per_s2;
  const double z2 = dz1 + k1 * z1;
  const double dz2 = ddz1 + k1 * dz1;
  return dz2 + k2 * z2;
}

}  // namespace hyservo::detail
