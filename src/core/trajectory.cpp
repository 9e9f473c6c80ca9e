#include "hyservo/core/trajectory.hpp"

#include <cmath>

namespace hyservo {

ReferenceSample SineRampTrajectory::evaluate(double t) const noexcept {
  const double w = angular_frequency_rad_per_s;
  const double c = ramp_rate_per_s2;
  const double s0 = std::sin(w * t);
  const double c0 = std::cos(w * t);
  // s = sin(ωt) and its derivatives
  const double s1 = w * c0, s2 = -w * w * s0, s3 = -w * w * w * c0;
  // g = 1 − exp(−c t²) and its derivatives
  const double e = std::exp(-c * t * t);
  const double g0 = 1.0 - e;
  const double g1 = 2.0 * c * t * e;
  const double g2 = (2.0 * c - 4.0 * c * c * t * t) * e;
  const double g3 = (-12.0 * c * c * t + 8.0 * c * c * c * t * t * t) * e;
  const double a = amplitude_m;
  return ReferenceSample{
      a * s0 * g0,
      a * (s1 * g0 + s0 * g1),
      a * (s2 * g0 + 2.0 * s1 * g1 + s0 * g2),
      a * (s3 * g0 + 3.0 * s2 * g1 + 3.0 * s1 * g2 + s0 * g3),
  };
}

Smoothstep7 smoothstep7(double tau) noexcept {
  if (tau <= 0.0) return {0.0, 0.0, 0.0, 0.0};
  if (tau >= 1.0) return {1.0, 0.0, 0.0, 0.0};
  const double t2 = tau * tau, t3 = t2 * tau, t4 = t3 * tau;
  return {
      t4 * (35.0 + tau * (-84.0 + tau * (70.0 - 20.0 * tau))),
      t3 * (140.0 + tau * (-420.0 + tau * (420.0 - 140.0 * tau))),
      t2 * (420.0 + tau * (-1680.0 + tau * (2100.0 - 840.0 * tau))),
      tau * (840.0 + tau * (-5040.0 + tau * (8400.0 - 4200.0 * tau))),
  };
}

ReferenceSample PointToPointTrajectory::evaluate(double t) const noexcept {
  const double period = 2.0 * (move_time_s + dwell_time_s);
  double tp = std::fmod(t, period);
  if (tp < 0.0) tp += period;
  const double half = move_time_s + dwell_time_s;
  const bool returning = tp >= half;
  const double tau = (returning ? tp - half : tp) / move_time_s;
  const Smoothstep7 s = smoothstep7(tau);
  const double a = amplitude_m;
  const double sign = returning ? -1.0 : 1.0;
  const double inv_T = 1.0 / move_time_s;
  return ReferenceSample{
      returning ? a * (1.0 - s.s) : a * s.s,
      sign * a * s.ds * inv_T,
      sign * a * s.d2s * inv_T * inv_T,
      sign * a * s.d3s * inv_T * inv_T * inv_T,
  };
}

ReferenceSample SineTrajectory::evaluate(double t) const noexcept {
  const double w = angular_frequency_rad_per_s;
  const double ph = w * t + phase_rad;
  const double s = std::sin(ph), c = std::cos(ph);
  const double a = amplitude_m;
  return ReferenceSample{offset_m + a * s, a * w * c, -a * w * w * s, -a * w * w * w * c};
}

ReferenceSample evaluate(const Trajectory& trajectory, double t_s) noexcept {
  return std::visit([t_s](const auto& tr) { return tr.evaluate(t_s); }, trajectory);
}

}  // namespace hyservo
