// The metrics of a run, described once: name (as in summary.json, montecarlo.json, samples.csv
// and the batch CSV), unit, one-line description, how tables show it, and whether a Monte Carlo
// study summarises its distribution. Every writer, reader, table printer and the report (through
// summary.json's `schema` block) reads this table.
//
// Most are tracking-error and input measures over fixed windows, named with their SI unit; the
// step_* ones are python-control's step_info (RiseTime, SettlingTime, Overshoot, Undershoot,
// Peak, PeakTime, and the error left at the end), for a reference that is a step
// (detail/step_response.hpp, docs/metrics.md).
#pragma once

#include <optional>
#include <span>
#include <string_view>
#include <variant>

#include "hyservo/core/fields.hpp"

namespace hyservo {

/// The fixed windows the windowed metrics use, from the scenario's [metrics] table.
struct MetricWindows {
  double final_window_s = 5.0;      ///< max_abs_error_final_m: the last this many seconds
  double disturbance_tail_s = 0.5;  ///< the disturbance window is extended by this after its end
  double error_band_m = 1e-4;       ///< last_outside_band_s: the band |z1| <= this
};

/// [metrics]: every key optional.
inline constexpr Field<MetricWindows> kMetricWindowFields[] = {
    {{"final_window_s", "s", Range::positive(), kStructDefault,
      "the last part of the horizon max_abs_error_final_m covers"},
     &MetricWindows::final_window_s},
    {{"disturbance_tail_s", "s", Range::non_negative(), kStructDefault,
      "time after the disturbance window's end still counted as 'during' it"},
     &MetricWindows::disturbance_tail_s},
    {{"error_band_m", "m", Range::positive(), kStructDefault,
      "the band |z1| <= error_band_m of last_outside_band_s (recovery after a transient)"},
     &MetricWindows::error_band_m}};

/// Metrics over every controller period (not only the stored ones). Error z1 = x1 − x1d.
struct Metrics {
  double max_abs_error_m = 0.0;
  double rms_error_m = 0.0;
  /// over the final window (last 5 s by default); empty when that window is longer than the run
  /// (it would be the whole run's, not the end's)
  std::optional<double> max_abs_error_final_m;
  /// over the disturbance window and its tail; empty when there is no window or the run has no
  /// period in it
  std::optional<double> max_abs_error_disturbance_m;
  /// over [0, start of the disturbance window); empty when there is no window or it starts at 0
  std::optional<double> max_abs_error_before_disturbance_m;
  double max_abs_u_cmd_V = 0.0;
  double max_abs_u_V = 0.0;
  double saturated_fraction = 0.0;  ///< share of periods with |u_cmd| > u_sat
  /// Σ|u_cmd,k − u_cmd,k−1| / (time from the first to the last period) [V/s]: the command's
  /// total variation per second, the chattering measure (a tracking command of amplitude a at
  /// frequency f has 4af; a command switching ±γ1 every period has 2γ1/T_s)
  double u_cmd_variation_V_per_s = 0.0;
  /// the same share over the disturbance window and its tail, and over the time before it;
  /// empty as the errors there are
  std::optional<double> saturated_fraction_disturbance;
  std::optional<double> saturated_fraction_before_disturbance;
  std::optional<double> first_saturation_s;
  std::optional<double> last_saturation_s;  ///< the end of the last saturated phase
  /// the last period with |z1| > [metrics] error_band_m: the error stays in the band after it
  std::optional<double> last_outside_band_s;
  /// Of a step reference (empty otherwise; docs/metrics.md): times from the step's start.
  std::optional<double> step_rise_time_s;      ///< from 10 % to 90 % of the step
  std::optional<double> step_settling_time_s;  ///< into the ±2 % band for good (empty: never)
  std::optional<double> step_overshoot_percent;
  std::optional<double> step_undershoot_percent;
  std::optional<double> step_peak_m;                ///< x1 farthest from the step's initial value
  std::optional<double> step_peak_time_s;           ///< its time
  std::optional<double> step_steady_state_error_m;  ///< x1 − final value at the response's end
  long periods = 0;                                 ///< controller periods evaluated
};

struct MetricInfo {
  std::string_view name;
  std::string_view unit;          ///< SI; empty: a share or a count
  std::string_view label;         ///< short, for tables and the report
  std::string_view description;   ///< one line
  double display_scale = 1.0;     ///< tables show value × scale ...
  std::string_view display_unit;  ///< ... in this unit (errors in mm)
  bool distribution = true;       ///< summarised by a Monte Carlo study
  std::variant<double Metrics::*, std::optional<double> Metrics::*, long Metrics::*> member;
};

inline constexpr MetricInfo kMetrics[] = {
    {"max_abs_error_m", "m", "max |z1|", "largest tracking error |x1 - x1d| over the run", 1e3,
     "mm", true, &Metrics::max_abs_error_m},
    {"rms_error_m", "m", "rms z1", "root mean square of z1 over every period", 1e3, "mm", true,
     &Metrics::rms_error_m},
    {"max_abs_error_before_disturbance_m", "m", "max |z1| before the disturbance",
     "largest |z1| before the disturbance window starts (null without a window)", 1e3, "mm", true,
     &Metrics::max_abs_error_before_disturbance_m},
    {"max_abs_error_disturbance_m", "m", "max |z1| in the disturbance window",
     "largest |z1| in the disturbance window and its tail ([metrics] disturbance_tail_s)", 1e3,
     "mm", true, &Metrics::max_abs_error_disturbance_m},
    {"max_abs_error_final_m", "m", "max |z1| at the end",
     "largest |z1| over the final window ([metrics] final_window_s; null if the run is shorter)",
     1e3, "mm", true, &Metrics::max_abs_error_final_m},
    {"max_abs_u_cmd_V", "V", "max |u_cmd|", "largest command before the actuator limit", 1.0, "V",
     true, &Metrics::max_abs_u_cmd_V},
    {"max_abs_u_V", "V", "max |u| applied", "largest input after the limit", 1.0, "V", true,
     &Metrics::max_abs_u_V},
    {"saturated_fraction", "", "share |u_cmd| > u_sat",
     "share of periods whose command exceeds the limit", 1.0, "", true,
     &Metrics::saturated_fraction},
    {"saturated_fraction_before_disturbance", "", "the same, before the disturbance",
     "that share before the disturbance window", 1.0, "", false,
     &Metrics::saturated_fraction_before_disturbance},
    {"saturated_fraction_disturbance", "", "the same, in the disturbance window",
     "that share in the disturbance window and its tail", 1.0, "", false,
     &Metrics::saturated_fraction_disturbance},
    {"u_cmd_variation_V_per_s", "V/s", "total variation of u_cmd per second",
     "sum of |u_cmd,k - u_cmd,k-1| per second: the chattering measure", 1.0, "V/s", true,
     &Metrics::u_cmd_variation_V_per_s},
    {"first_saturation_s", "s", "first saturation",
     "time of the first period whose command exceeds the limit (null if none)", 1.0, "s", false,
     &Metrics::first_saturation_s},
    {"last_saturation_s", "s", "last saturation",
     "time of the last period whose command exceeds the limit (null if none)", 1.0, "s", false,
     &Metrics::last_saturation_s},
    {"last_outside_band_s", "s", "last |z1| beyond the band",
     "time of the last period with |z1| > [metrics] error_band_m (null if none): from the next "
     "period on the error stays in the band",
     1.0, "s", false, &Metrics::last_outside_band_s},
    {"step_rise_time_s", "s", "rise time", "step reference: time from 10 % to 90 % of the step",
     1.0, "s", true, &Metrics::step_rise_time_s},
    {"step_settling_time_s", "s", "settling time",
     "step reference: time from the step's start until x1 stays within 2 % of the step (null if "
     "it never does)",
     1.0, "s", true, &Metrics::step_settling_time_s},
    {"step_overshoot_percent", "", "overshoot %",
     "step reference: how far x1 passes the final value, in % of the step", 1.0, "%", true,
     &Metrics::step_overshoot_percent},
    {"step_undershoot_percent", "", "undershoot %",
     "step reference: how far x1 first moves the wrong way, in % of the step", 1.0, "%", true,
     &Metrics::step_undershoot_percent},
    {"step_peak_m", "m", "peak", "step reference: x1 farthest from the step's initial value", 1e3,
     "mm", false, &Metrics::step_peak_m},
    {"step_peak_time_s", "s", "peak time", "step reference: the time of step_peak_m from the step",
     1.0, "s", false, &Metrics::step_peak_time_s},
    {"step_steady_state_error_m", "m", "steady-state error",
     "step reference: x1 minus the final value at the end of the response", 1e3, "mm", true,
     &Metrics::step_steady_state_error_m},
    {"periods", "", "controller periods", "controller periods evaluated", 1.0, "", false,
     &Metrics::periods}};

/// The value of metric `info` of `m` (nullopt where it is empty).
std::optional<double> metric_value(const Metrics& m, const MetricInfo& info) noexcept;
/// The metric named `name`, or nullptr.
const MetricInfo* find_metric(std::string_view name) noexcept;

}  // namespace hyservo
