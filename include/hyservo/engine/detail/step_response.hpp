// Step-response metrics with python-control's step_info definitions (rise time between 10 % and
// 90 %, settling time to a 2 % band, overshoot, undershoot, peak and its time), online over the
// periods of a run, for the references that are a step: docs/metrics.md says which.
#pragma once

#include <cmath>
#include <limits>
#include <optional>

#include "hyservo/core/trajectory.hpp"
#include "hyservo/engine/metrics.hpp"

namespace hyservo::detail {

/// The step a reference makes: from `initial_m` to `final_m` at `start_s`, its response measured
/// on [start_s, end_s].
struct StepSpec {
  double start_s = 0.0;
  double end_s = 0.0;
  double initial_m = 0.0;
  double final_m = 0.0;
};

/// The step of `trajectory`, if it is one: a step; a constant away from the initial position
/// `y0_m` (a step at t = 0); the first move of a point-to-point or square reference (up to its
/// next edge). Runs to `horizon_s`.
inline std::optional<StepSpec> step_of(const Trajectory& trajectory, double y0_m,
                                       double horizon_s) noexcept {
  if (const auto* s = std::get_if<StepTrajectory>(&trajectory)) {
    if (s->final_m == s->initial_m) return std::nullopt;
    return StepSpec{s->start_s, horizon_s, s->initial_m, s->final_m};
  }
  if (const auto* c = std::get_if<ConstantTrajectory>(&trajectory)) {
    if (c->position_m == y0_m) return std::nullopt;
    return StepSpec{0.0, horizon_s, y0_m, c->position_m};
  }
  if (const auto* p = std::get_if<PointToPointTrajectory>(&trajectory)) {
    if (p->amplitude_m == 0.0) return std::nullopt;
    return StepSpec{0.0, std::fmin(horizon_s, p->move_time_s + p->dwell_time_s), 0.0,
                    p->amplitude_m};
  }
  if (const auto* q = std::get_if<SquareTrajectory>(&trajectory)) {
    if (q->high_m == q->low_m) return std::nullopt;
    return StepSpec{0.0, std::fmin(horizon_s, 0.5 * q->period_s), q->low_m, q->high_m};
  }
  return std::nullopt;
}

/// The response y(t_k) of one run to a StepSpec, period by period; r = (y − initial) / (final −
/// initial) is the response as a share of the step.
class StepResponseAccumulator {
 public:
  explicit StepResponseAccumulator(const StepSpec& s) : s_(s) {}

  void add(double t, double y) noexcept {
    if (t < s_.start_s || t > s_.end_s) return;
    const double r = (y - s_.initial_m) / (s_.final_m - s_.initial_m);
    if (std::isnan(rise_low_) && r >= 0.1) rise_low_ = t;
    if (std::isnan(rise_high_) && r >= 0.9) rise_high_ = t;
    if (std::fabs(r - 1.0) >= 0.02) {
      outside_ = true;  // the next period, if inside, is the settling candidate
      settled_at_ = kNone;
    } else if (std::isnan(settled_at_)) {
      settled_at_ = t;
    }
    max_r_ = std::fmax(max_r_, r);
    min_r_ = std::fmin(min_r_, r);
    if (std::fabs(y - s_.initial_m) > peak_distance_) {
      peak_distance_ = std::fabs(y - s_.initial_m);
      peak_m_ = y;
      peak_t_ = t;
    }
    last_y_ = y;
    any_ = true;
  }

  void finish(Metrics& m) const noexcept {
    if (!any_) return;
    if (!std::isnan(rise_low_) && !std::isnan(rise_high_)) {
      m.step_rise_time_s = rise_high_ - rise_low_;
    }
    if (!std::isnan(settled_at_)) {
      m.step_settling_time_s = (outside_ ? settled_at_ : s_.start_s) - s_.start_s;
    }
    m.step_overshoot_percent = 100.0 * std::fmax(0.0, max_r_ - 1.0);
    m.step_undershoot_percent = 100.0 * std::fmax(0.0, -min_r_);
    m.step_peak_m = peak_m_;
    m.step_peak_time_s = peak_t_ - s_.start_s;
    m.step_steady_state_error_m = last_y_ - s_.final_m;
  }

 private:
  static constexpr double kNone = std::numeric_limits<double>::quiet_NaN();  // not reached
  StepSpec s_;
  double rise_low_ = kNone, rise_high_ = kNone, settled_at_ = kNone;
  bool outside_ = false;
  double max_r_ = -std::numeric_limits<double>::infinity();
  double min_r_ = std::numeric_limits<double>::infinity();
  double peak_distance_ = -1.0, peak_m_ = 0.0, peak_t_ = 0.0, last_y_ = 0.0;
  bool any_ = false;
};

}  // namespace hyservo::detail
