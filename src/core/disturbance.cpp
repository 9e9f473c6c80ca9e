#include "hyservo/core/disturbance.hpp"

#include <algorithm>
#include <cmath>

namespace hyservo {

DisturbanceSample WindowSineDisturbance::evaluate(double t) const noexcept {
  if (t < start_s || t > end_s) return {};
  const double ph = angular_frequency_rad_per_s * (t - start_s);
  const double w = angular_frequency_rad_per_s;
  return {amplitude_N * std::sin(ph), amplitude_N * w * std::cos(ph),
          -amplitude_N * w * w * std::sin(ph)};
}

DisturbanceSample ConstantDisturbance::evaluate(double t) const noexcept {
  return t >= start_s ? DisturbanceSample{value_N, 0.0, 0.0} : DisturbanceSample{};
}

DisturbanceSample SampledForceDisturbance::evaluate(double t) const noexcept {
  const std::vector<double>& f = *samples_N;
  const double position = (t - start_s) / step_s;
  const auto last = static_cast<double>(f.size() - 1);
  if (!(position >= 0.0 && position <= last)) return {};
  const auto i = std::min(static_cast<std::size_t>(position), f.size() - 2);
  const double fraction = position - static_cast<double>(i);
  const double slope = f[i + 1] - f[i];
  return {scale * (f[i] + fraction * slope), scale * slope / step_s, 0.0};
}

Disturbance::Disturbance(std::vector<DisturbanceComponent> components)
    : components_(std::move(components)) {
  if (components_.empty()) return;
  support_begin_s_ = std::numeric_limits<double>::infinity();
  support_end_s_ = -std::numeric_limits<double>::infinity();
  for (const auto& c : components_) {
    if (const auto* w = std::get_if<WindowSineDisturbance>(&c)) {
      support_begin_s_ = std::min(support_begin_s_, w->start_s);
      support_end_s_ = std::max(support_end_s_, w->end_s);
    } else if (const auto* f = std::get_if<SampledForceDisturbance>(&c)) {
      support_begin_s_ = std::min(support_begin_s_, f->start_s);
      support_end_s_ = std::max(support_end_s_, f->end_s());
    } else {
      support_begin_s_ = std::min(support_begin_s_, std::get<ConstantDisturbance>(c).start_s);
      support_end_s_ = std::numeric_limits<double>::infinity();
    }
  }
}

DisturbanceSample Disturbance::evaluate_components(double t_s) const noexcept {
  DisturbanceSample sum;
  for (const auto& c : components_) {
    const DisturbanceSample s = std::visit([t_s](const auto& d) { return d.evaluate(t_s); }, c);
    sum.f_N += s.f_N;
    sum.df_N_per_s += s.df_N_per_s;
    sum.d2f_N_per_s2 += s.d2f_N_per_s2;
  }
  return sum;
}

std::optional<std::pair<double, double>> Disturbance::window() const noexcept {
  std::optional<std::pair<double, double>> w;
  for (const auto& c : components_) {
    if (const auto* ws = std::get_if<WindowSineDisturbance>(&c)) {
      if (!w) {
        w = std::pair{ws->start_s, ws->end_s};
      } else {
        w->first = std::min(w->first, ws->start_s);
        w->second = std::max(w->second, ws->end_s);
      }
    }
  }
  return w;
}

}  // namespace hyservo
