// Desired trajectories x1d(t) with analytic derivatives up to the third, as u_a of (12) needs
// x⃛1d. Nothing here differentiates numerically.
#pragma once

#include <variant>

namespace hyservo {

/// x1d and its first three time derivatives at one instant.
struct ReferenceSample {
  double x_m = 0.0;         ///< x1d
  double v_m_per_s = 0.0;   ///< ẋ1d
  double a_m_per_s2 = 0.0;  ///< ẍ1d
  double j_m_per_s3 = 0.0;  ///< x⃛1d
};

/// Case 1 (Fig. 3): x1d = a sin(ω t) (1 − exp(−c t²)); the paper has a = 20 mm, ω = π rad/s,
/// c = 0.01 s⁻².
struct SineRampTrajectory {
  double amplitude_m = 0.020;
  double angular_frequency_rad_per_s = 3.14159265358979323846;
  double ramp_rate_per_s2 = 0.01;
  ReferenceSample evaluate(double t_s) const noexcept;
  bool operator==(const SineRampTrajectory&) const = default;
};

/// Case 2 (Fig. 7), read as in our reading in docs/paper-reproduction.md: rest-to-rest moves 0 → a
/// in `move_time_s` with the degree-7 smoothstep s(τ) = 35τ⁴ − 84τ⁵ + 70τ⁶ − 20τ⁷ (continuous
/// jerk), a dwell of `dwell_time_s`, a → 0 in `move_time_s`, a dwell; period 2 (move + dwell),
/// repeated from t = 0.
struct PointToPointTrajectory {
  double amplitude_m = 0.020;
  double move_time_s = 2.0;
  double dwell_time_s = 3.0;
  ReferenceSample evaluate(double t_s) const noexcept;
  bool operator==(const PointToPointTrajectory&) const = default;
};

/// x1d = a sin(ω t + φ) + offset: a test trajectory.
struct SineTrajectory {
  double amplitude_m = 0.0;
  double angular_frequency_rad_per_s = 1.0;
  double phase_rad = 0.0;
  double offset_m = 0.0;
  ReferenceSample evaluate(double t_s) const noexcept;
  bool operator==(const SineTrajectory&) const = default;
};

/// x1d = constant: a set-point regulation test.
struct ConstantTrajectory {
  double position_m = 0.0;
  ReferenceSample evaluate(double /*t_s*/) const noexcept { return {position_m, 0.0, 0.0, 0.0}; }
  bool operator==(const ConstantTrajectory&) const = default;
};

using Trajectory =
    std::variant<SineRampTrajectory, PointToPointTrajectory, SineTrajectory, ConstantTrajectory>;

ReferenceSample evaluate(const Trajectory& trajectory, double t_s) noexcept;

/// The degree-7 smoothstep and its derivatives with respect to τ ∈ [0, 1] (clamped outside).
struct Smoothstep7 {
  double s, ds, d2s, d3s;
};
Smoothstep7 smoothstep7(double tau) noexcept;

}  // namespace hyservo
