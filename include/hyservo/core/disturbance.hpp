// External force f(t) of (1) (m ÿ = P_L A − B ẏ − f) with its time derivative ḟ, which enters
// δ(t) of (5).
#pragma once

#include <cmath>
#include <limits>
#include <memory>
#include <optional>
#include <variant>
#include <vector>

namespace hyservo {

struct DisturbanceSample {
  double f_N = 0.0;
  double df_N_per_s = 0.0;    ///< ḟ (one-sided at a window's ends, where it jumps)
  double d2f_N_per_s2 = 0.0;  ///< f̈
};

/// Fig. 4, read as in our reading in docs/paper-reproduction.md: f = a sin(ω (t − t0)) for t0 ≤ t ≤
/// t1, 0 elsewhere. The paper's case: a = 1000 N, ω = π rad/s, [t0, t1] = [10, 12] s (one full
/// period).
struct WindowSineDisturbance {
  double amplitude_N = 1000.0;
  double angular_frequency_rad_per_s = 3.14159265358979323846;
  double start_s = 10.0;
  double end_s = 12.0;
  DisturbanceSample evaluate(double t_s) const noexcept;
  /// f alone: evaluate(t).f_N bit for bit, one sine instead of a sine and a cosine.
  double force_N(double t_s) const noexcept {
    if (t_s < start_s || t_s > end_s) return 0.0;
    return amplitude_N * std::sin(angular_frequency_rad_per_s * (t_s - start_s));
  }
  bool operator==(const WindowSineDisturbance&) const = default;
};

/// f = value for t ≥ start_s (a step), 0 before.
struct ConstantDisturbance {
  double value_N = 0.0;
  double start_s = 0.0;
  DisturbanceSample evaluate(double t_s) const noexcept;
  double force_N(double t_s) const noexcept { return t_s >= start_s ? value_N : 0.0; }
  bool operator==(const ConstantDisturbance&) const = default;
};

/// f given at samples t_i = start + i Δ, i = 0 … n − 1 (a measured force, read from a file by
/// the scenario), times `scale`: linear between samples (so ḟ is piecewise constant and f̈ = 0),
/// 0 outside [start, start + (n − 1) Δ].
struct SampledForceDisturbance {
  double start_s = 0.0;
  double step_s = 1.0;
  double scale = 1.0;
  std::shared_ptr<const std::vector<double>> samples_N;  // n >= 2; shared by copies
  double end_s() const noexcept {
    return start_s + step_s * static_cast<double>(samples_N->size() - 1);
  }
  DisturbanceSample evaluate(double t_s) const noexcept;
  double force_N(double t_s) const noexcept { return evaluate(t_s).f_N; }
  bool operator==(const SampledForceDisturbance& o) const noexcept {
    return start_s == o.start_s && step_s == o.step_s && scale == o.scale &&
           (samples_N == o.samples_N || *samples_N == *o.samples_N);
  }
};

using DisturbanceComponent =
    std::variant<WindowSineDisturbance, ConstantDisturbance, SampledForceDisturbance>;

/// A sum of components; no components means f ≡ 0. Evaluation allocates nothing.
class Disturbance {
 public:
  Disturbance() = default;
  explicit Disturbance(std::vector<DisturbanceComponent> components);
  DisturbanceSample evaluate(double t_s) const noexcept {
    // Outside the span where any component acts the force is zero: answered without a visit.
    if (t_s < support_begin_s_ || t_s > support_end_s_) return {};
    return evaluate_components(t_s);
  }
  /// f alone, evaluate(t).f_N bit for bit (the closed loop needs no derivative): what the
  /// simulator evaluates at every RK4 stage time.
  double force_N(double t_s) const noexcept {
    if (t_s < support_begin_s_ || t_s > support_end_s_) return 0.0;
    return force_components_N(t_s);
  }
  const std::vector<DisturbanceComponent>& components() const noexcept { return components_; }
  bool operator==(const Disturbance& o) const noexcept { return components_ == o.components_; }
  /// [begin, end] outside which f = 0 (begin > end when there is no component).
  std::pair<double, double> support() const noexcept { return {support_begin_s_, support_end_s_}; }
  /// The window [start, end] spanned by the window components, if any: the "disturbance window"
  /// over which the metrics look at the error.
  std::optional<std::pair<double, double>> window() const noexcept;

 private:
  DisturbanceSample evaluate_components(double t_s) const noexcept;
  // Inline, as are the components' force_N: no call at every stage time.
  double force_components_N(double t_s) const noexcept {
    double f = 0.0;  // the sum in evaluate_components' order
    for (const auto& c : components_) {
      f += std::visit([t_s](const auto& d) { return d.force_N(t_s); }, c);
    }
    return f;
  }

  std::vector<DisturbanceComponent> components_;
  double support_begin_s_ = 1.0;  // empty support [1, 0] when there is no component
  double support_end_s_ = 0.0;
};

}  // namespace hyservo
