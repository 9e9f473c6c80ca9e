// The closed loop of one plant model run from t = 0 to the horizon, with its metrics: a template
// so that every plant model (a plugin's too) gets its own compiled loop. Used through
// PlantModel (simulator.hpp); not an interface of its own.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "hyservo/core/interrupt.hpp"
#include "hyservo/engine/closed_loop.hpp"
#include "hyservo/engine/metrics.hpp"
#include "hyservo/engine/run_inputs.hpp"
#include "hyservo/engine/simulation_config.hpp"

namespace hyservo::detail {

// Fixed signals, in this order, before the controller's internals.
enum Column : std::size_t { kTime, kX1d, kX1, kX2, kX3, kZ1, kUcmd, kU, kF, kPL, kFixedColumns };
inline constexpr const char* kFixedNames[kFixedColumns] = {
    "time_s", "x1d_m",   "x1_m", "x2_m_per_s", "x3_m_per_s2",
    "z1_m",   "u_cmd_V", "u_V",  "f_N",        "pL_Pa"};

inline std::string format_value(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.9g", v);
  return buf;
}

class MetricsAccumulator {
 public:
  MetricsAccumulator(double horizon_s, double u_sat_V, const MetricWindows& windows,
                     std::optional<std::pair<double, double>> w)
      : final_from_s_(horizon_s - windows.final_window_s),
        band_m_(windows.error_band_m),
        u_sat_V_(u_sat_V),
        has_window_(w.has_value()),
        window_first_s_(w ? w->first : 0.0),
        window_last_s_(w ? w->second + windows.disturbance_tail_s : 0.0) {}
  // Inline in the period loops (out of line it is a call through the PLT every period). The
  // window's periods: before it t < first; during it first <= t <= second + tail.
  [[gnu::always_inline]] void add(double t, double z1, double u_cmd, double u) noexcept {
    const double e = std::fabs(z1);
    m_.max_abs_error_m = std::max(m_.max_abs_error_m, e);
    if (e > band_m_) m_.last_outside_band_s = t;
    sum_sq_ += z1 * z1;
    if (t >= final_from_s_) m_.max_abs_error_final_m = std::max(m_.max_abs_error_final_m, e);
    const double abs_u_cmd = std::fabs(u_cmd);
    m_.max_abs_u_cmd_V = std::max(m_.max_abs_u_cmd_V, abs_u_cmd);
    if (m_.periods > 0) variation_V_ += std::fabs(u_cmd - last_u_cmd_);
    last_u_cmd_ = u_cmd;
    last_t_ = t;
    m_.max_abs_u_V = std::max(m_.max_abs_u_V, std::fabs(u));
    const bool saturated = abs_u_cmd > u_sat_V_;
    if (saturated) {
      ++saturated_;
      if (!m_.first_saturation_s) m_.first_saturation_s = t;
      m_.last_saturation_s = t;
    }
    if (has_window_) {
      if (t < window_first_s_) {
        max_before_m_ = std::max(max_before_m_, e);
        ++before_;
        saturated_before_ += saturated ? 1 : 0;
      } else if (t <= window_last_s_) {
        max_during_m_ = std::max(max_during_m_, e);
        ++during_;
        saturated_during_ += saturated ? 1 : 0;
      }
    }
    ++m_.periods;
  }
// GCC 12 warns that copying a disengaged std::optional<double> reads its payload (GCC bug 80635,
// a false positive: the payload is never read unless engaged).
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif
  Metrics finish() const {
    Metrics m = m_;
    if (m.periods > 0) {
      m.rms_error_m = std::sqrt(sum_sq_ / static_cast<double>(m.periods));
      m.saturated_fraction = static_cast<double>(saturated_) / static_cast<double>(m.periods);
    }
    if (last_t_ > 0.0) m.u_cmd_variation_V_per_s = variation_V_ / last_t_;
    if (has_window_) {
      auto share = [](long n, long of) {
        return of > 0 ? static_cast<double>(n) / static_cast<double>(of) : 0.0;
      };
      m.max_abs_error_disturbance_m = max_during_m_;
      m.max_abs_error_before_disturbance_m = max_before_m_;
      m.saturated_fraction_disturbance = share(saturated_during_, during_);
      m.saturated_fraction_before_disturbance = share(saturated_before_, before_);
    }
    return m;
  }
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic pop
#endif

 private:
  double final_from_s_;
  double band_m_;
  double u_sat_V_;
  bool has_window_;
  double window_first_s_, window_last_s_;  // the disturbance window and its tail, if any
  Metrics m_;
  double sum_sq_ = 0.0;
  double variation_V_ = 0.0, last_u_cmd_ = 0.0, last_t_ = 0.0;
  double max_before_m_ = 0.0, max_during_m_ = 0.0;  // max |z1| before and during the window
  long saturated_ = 0;
  long before_ = 0, saturated_before_ = 0, during_ = 0, saturated_during_ = 0;
};

inline std::string fault_message(Fault fault, const PeriodRecord& r, const PlantParameters& truth,
                                 double period_s) {
  const double t_next = r.t_s + period_s;
  switch (fault) {
    case Fault::command_not_finite:
      return "t = " + format_value(r.t_s) + " s: u_cmd_V = " + format_value(r.u_cmd_V) +
             " is not finite; run stopped";
    case Fault::state_not_finite:
      return "t = " + format_value(t_next) +
             " s: plant state is not finite (x1_m = " + format_value(r.next_state.y_m) +
             ", x2_m_per_s = " + format_value(r.next_state.v_m_per_s) +
             ", pL_Pa = " + format_value(r.next_state.pL_Pa) + "); run stopped";
    case Fault::pressure_envelope:
      return "t = " + format_value(t_next) + " s: pL_Pa = " + format_value(r.next_state.pL_Pa) +
             " puts a chamber pressure outside (P_r, P_s) = (" +
             format_value(truth.return_pressure_Pa) + ", " +
             format_value(truth.supply_pressure_Pa) +
             ") Pa (Assumption 1: P_r < P_1, P_2 < P_s); run stopped";
    default:
      return {};
  }
}

inline constexpr std::size_t kRowCapacity = 24;  // the fixed signals and up to 14 internals

/// Throws std::invalid_argument when the controller has more internal signals than a recorded
/// row holds (simulate() refuses such a controller whether or not it records).
inline void check_recorder_capacity(const Controller& controller) {
  if (kFixedColumns + controller.internal_names().size() > kRowCapacity) {
    throw std::invalid_argument(std::string("simulate: controller '") + controller.name() +
                                "' has more internal signals than the recorder holds");
  }
}

template <PlantConcept Plant>
SimulationResult run_closed_loop(const Plant& plant, const PlantParameters& nominal,
                                 Controller& controller, const Trajectory& trajectory,
                                 const Disturbance& disturbance, const SimulationConfig& cfg,
                                 const char* model_name, const PrecomputedInputs* pre,
                                 SeriesSink* sink) {
  ClosedLoop<Plant> loop(plant, nominal, controller, trajectory, disturbance, cfg, pre);
  const long periods = loop.periods();

  SimulationResult result;
  result.controller = controller.name();
  result.plant_model = model_name;
  result.substeps = loop.substeps();

  const auto internals = controller.internal_names();
  TimeSeries& ts = result.series;
  std::vector<std::string> names;
  for (const char* n : kFixedNames) names.emplace_back(n);
  for (const char* n : internals) names.emplace_back(n);
  if (cfg.record && sink) {
    sink->begin(names);
  } else if (cfg.record) {
    ts.names = names;
    ts.columns.resize(ts.names.size());
    const std::size_t rows = static_cast<std::size_t>(periods / cfg.record_every + 2);
    for (auto& c : ts.columns) c.reserve(rows);
  }
  check_recorder_capacity(controller);
  std::array<double, kRowCapacity> row{};
  const std::size_t width = names.size();

  MetricsAccumulator metrics(cfg.horizon_s, cfg.u_sat_V, cfg.windows, disturbance.window());
  for (long k = 0; k <= periods; ++k) {
    if (k % kStopCheckPeriods == 0 && stop_requested()) {
      result.completed = false;
      result.failure = "t = " + format_value(static_cast<double>(k) * cfg.period_s) +
                       " s: " + kInterruptedFailure;
      break;
    }
    const PeriodRecord r = loop.step();
    result.not_finite_from_start =
        k == 0 && (r.fault == Fault::command_not_finite || r.fault == Fault::state_not_finite);
    if (r.fault == Fault::command_not_finite) {
      result.completed = false;
      result.failure = fault_message(r.fault, r, plant.parameters(), cfg.period_s);
      break;
    }
    const double z1 = r.state.y_m - r.reference.x_m;
    metrics.add(r.t_s, z1, r.u_cmd_V, r.u_V);
    if (cfg.record && (k % cfg.record_every == 0 || k == periods)) {
      const double fixed[kFixedColumns] = {
          r.t_s,     r.reference.x_m, r.state.y_m, r.state.v_m_per_s, r.x3_m_per_s2, z1,
          r.u_cmd_V, r.u_V,           r.f_N,       r.state.pL_Pa};
      std::copy(std::begin(fixed), std::end(fixed), row.begin());
      for (std::size_t i = kFixedColumns; i < width; ++i) {
        row[i] = controller.internal(i - kFixedColumns);
      }
      if (sink) {
        sink->row(std::span<const double>(row.data(), width));
      } else {
        for (std::size_t i = 0; i < width; ++i) ts.columns[i].push_back(row[i]);
      }
    }
    if (r.fault != Fault::none) {
      result.completed = false;
      result.failure = fault_message(r.fault, r, plant.parameters(), cfg.period_s);
      break;
    }
  }
  result.metrics = metrics.finish();
  if (cfg.record && sink) sink->end(result.completed);
  return result;
}

}  // namespace hyservo::detail
