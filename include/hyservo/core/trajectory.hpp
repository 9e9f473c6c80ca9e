// Desired trajectories x1d(t) with analytic derivatives up to the third, as u_a of (12) needs
// x⃛1d. Nothing here differentiates numerically.
#pragma once

#include <array>
#include <memory>
#include <variant>
#include <vector>

namespace hyservo {

/// x1d and its first three time derivatives at one instant.
struct ReferenceSample {
  double x_m = 0.0;         ///< x1d
  double v_m_per_s = 0.0;   ///< ẋ1d
  double a_m_per_s2 = 0.0;  ///< ẍ1d
  double j_m_per_s3 = 0.0;  ///< x⃛1d
  bool operator==(const ReferenceSample&) const = default;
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

/// A set-point step from initial_m to final_m beginning at start_s. Its edge is the degree-7
/// smoothstep over transition_s (> 0), so that x1d has a continuous jerk: an ideal step has no
/// x⃛1d for the feedforward u_a of (12) and (24) to use.
struct StepTrajectory {
  double initial_m = 0.0;
  double final_m = 0.0;
  double start_s = 0.0;
  double transition_s = 0.01;
  ReferenceSample evaluate(double t_s) const noexcept;
  bool operator==(const StepTrajectory&) const = default;
};

/// A square wave between low_m and high_m of period period_s: from t = 0, low_m → high_m, then
/// at half a period high_m → low_m, and so on; each edge the degree-7 smoothstep over
/// transition_s (0 < transition_s <= period_s / 2), as StepTrajectory's.
struct SquareTrajectory {
  double low_m = 0.0;
  double high_m = 0.0;
  double period_s = 1.0;
  double transition_s = 0.01;
  ReferenceSample evaluate(double t_s) const noexcept;
  bool operator==(const SquareTrajectory&) const = default;
};

/// x1d = offset + a sin φ(t), the frequency φ'(t)/2π swept from f0 to f1 over [0, T]: linearly,
/// f(t) = f0 + (f1 − f0) t / T, or logarithmically, f(t) = f0 (f1/f0)^(t/T); after T the
/// frequency stays f1. At t = 0, x1d = offset with ẋ1d = 2π f0 a (not at rest); at T, ẍ1d and
/// x⃛1d jump where the sweep stops.
struct ChirpTrajectory {
  double amplitude_m = 0.0;
  double offset_m = 0.0;
  double start_frequency_Hz = 1.0;
  double end_frequency_Hz = 10.0;
  double duration_s = 10.0;
  bool logarithmic = false;
  ReferenceSample evaluate(double t_s) const noexcept;
  bool operator==(const ChirpTrajectory&) const = default;
};

/// x1d = offset + Σ_i a_i sin(2π f_i t + φ_i): a multisine (phases as the scenario gives them,
/// or Schroeder's when it gives none: docs/scenarios.md).
struct MultisineTrajectory {
  double offset_m = 0.0;
  std::vector<double> amplitudes_m;
  std::vector<double> frequencies_Hz;
  std::vector<double> phases_rad;
  ReferenceSample evaluate(double t_s) const noexcept;
  bool operator==(const MultisineTrajectory&) const = default;
};

/// A reference given at samples t_i = i Δ, i = 0 … n − 1 (read from a file by the scenario), each
/// with x1d and its first three derivatives. Between two samples x1d is the degree-7 Hermite
/// polynomial that matches x1d, ẋ1d, ẍ1d and x⃛1d at both, so that x⃛1d is continuous; after the
/// last sample, x1d holds the last value at rest.
class SampledTrajectory {
 public:
  /// At least two samples, Δ > 0, all finite (throws std::invalid_argument otherwise).
  SampledTrajectory(double step_s, std::vector<ReferenceSample> samples);
  ReferenceSample evaluate(double t_s) const noexcept;
  double step_s() const noexcept { return step_s_; }
  double end_s() const noexcept { return step_s_ * static_cast<double>(samples_->size() - 1); }
  const std::vector<ReferenceSample>& samples() const noexcept { return *samples_; }
  bool operator==(const SampledTrajectory& o) const noexcept {
    return step_s_ == o.step_s_ && (samples_ == o.samples_ || *samples_ == *o.samples_);
  }

 private:
  double step_s_;
  std::shared_ptr<const std::vector<ReferenceSample>> samples_;  // shared by copies (studies)
  std::shared_ptr<const std::vector<std::array<double, 8>>> coefficients_;  // per interval, in τ
};

using Trajectory = std::variant<SineRampTrajectory, PointToPointTrajectory, SineTrajectory,
                                ConstantTrajectory, StepTrajectory, SquareTrajectory,
                                ChirpTrajectory, MultisineTrajectory, SampledTrajectory>;

ReferenceSample evaluate(const Trajectory& trajectory, double t_s) noexcept;

/// The degree-7 smoothstep and its derivatives with respect to τ ∈ [0, 1] (clamped outside).
struct Smoothstep7 {
  double s, ds, d2s, d3s;
};
Smoothstep7 smoothstep7(double tau) noexcept;

}  // namespace hyservo
