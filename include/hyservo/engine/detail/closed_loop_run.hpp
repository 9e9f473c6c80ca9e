// Runs of one plant model from t = 0 to the horizon through the period loop (period_loop.hpp),
// made into SimulationResults: simulate()'s group of one and simulate_together()'s group of many.
// A template so that every plant model (a plugin's too) gets its own compiled loop. Used through
// PlantModel (plant_model.hpp); not an interface of its own.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "hyservo/core/interrupt.hpp"
#include "hyservo/engine/detail/period_loop.hpp"
#include "hyservo/engine/detail/step_response.hpp"
#include "hyservo/engine/metrics.hpp"
#include "hyservo/engine/run_inputs.hpp"
#include "hyservo/engine/simulation_config.hpp"
#include "hyservo/engine/together.hpp"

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
        has_final_window_(windows.final_window_s <= horizon_s),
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
    if (t >= final_from_s_) max_final_m_ = std::max(max_final_m_, e);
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
    if (has_final_window_) m.max_abs_error_final_m = max_final_m_;
    if (m.periods > 0) {
      m.rms_error_m = std::sqrt(sum_sq_ / static_cast<double>(m.periods));
      m.saturated_fraction = static_cast<double>(saturated_) / static_cast<double>(m.periods);
    }
    if (last_t_ > 0.0) m.u_cmd_variation_V_per_s = variation_V_ / last_t_;
    if (has_window_) {
      auto share = [](long n, long of) {
        return of > 0 ? static_cast<double>(n) / static_cast<double>(of) : 0.0;
      };
      // Not applicable (empty) where the run has no period in that part.
      if (during_ > 0) {
        m.max_abs_error_disturbance_m = max_during_m_;
        m.saturated_fraction_disturbance = share(saturated_during_, during_);
      }
      if (before_ > 0) {
        m.max_abs_error_before_disturbance_m = max_before_m_;
        m.saturated_fraction_before_disturbance = share(saturated_before_, before_);
      }
    }
    return m;
  }
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic pop
#endif

 private:
  double final_from_s_;
  bool has_final_window_;  // the final window fits in the run
  double band_m_;
  double u_sat_V_;
  bool has_window_;
  double window_first_s_, window_last_s_;  // the disturbance window and its tail, if any
  Metrics m_;
  double max_final_m_ = 0.0;  // max |z1| over the final window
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

/// Whether `name` is a plain identifier: a letter or '_', then letters, digits and '_'.
inline bool plain_identifier(const char* name) noexcept {
  auto letter = [](char c) { return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || c == '_'; };
  if (name == nullptr || !letter(name[0])) return false;
  for (const char* c = name + 1; *c != '\0'; ++c) {
    if (!letter(*c) && !(*c >= '0' && *c <= '9')) return false;
  }
  return true;
}

/// Throws std::invalid_argument when the controller's internal signals cannot be recorded
/// beside the fixed columns: more than a row holds, or a name that is not a plain identifier,
/// is a fixed column's (a series' z1_m would be two signals) or another internal's.
/// simulate() refuses such a controller whether or not it records.
inline void check_recorder_capacity(const Controller& controller) {
  const std::string who = std::string("simulate: controller '") + controller.name() + "'";
  const std::span<const char* const> names = controller.internal_names();
  if (kFixedColumns + names.size() > kRowCapacity) {
    throw std::invalid_argument(who + " has more internal signals than the recorder holds");
  }
  for (std::size_t i = 0; i < names.size(); ++i) {
    const char* n = names[i];
    if (!plain_identifier(n)) {
      throw std::invalid_argument(who + " names internal signal " + std::to_string(i) + " '" +
                                  (n ? n : "(null)") +
                                  "': expected a plain identifier (letters, digits, '_')");
    }
    for (const char* fixed : kFixedNames) {
      if (std::string_view(n) == fixed) {
        throw std::invalid_argument(who + " names an internal signal '" + n +
                                    "', a fixed column's name; give it another");
      }
    }
    for (std::size_t j = 0; j < i; ++j) {
      if (std::string_view(n) == names[j]) {
        throw std::invalid_argument(who + " names two internal signals '" + n + "'");
      }
    }
  }
}

// The period loop's sink that makes SimulationResults: each run's metrics, its failure and, in a
// group of one whose settings record, its time series (into the result, or into `series`).
template <class G>
class ResultSink {
  using P = typename G::Plant;

 public:
  ResultSink(const G& g, const Trajectory& trajectory, std::span<SimulationResult> results,
             SeriesSink* series)
      : group_(g), results_(results), series_(series) {
    outs_.reserve(g.runs.size());
    for (std::size_t i = 0; i < g.runs.size(); ++i) {
      const Run<P>& r = g.runs[i];
      const Sample<P>& s = g.samples[r.sample];
      const SimulationConfig& c = *s.config;
      const std::optional<StepSpec> step = step_of(trajectory, c.initial.y_m, c.horizon_s);
      outs_.push_back(
          RunOut{MetricsAccumulator(c.horizon_s, c.u_sat_V, c.windows, s.disturbance->window()),
                 c.record ? c.record_every : 0,
                 step ? std::optional<StepResponseAccumulator>(*step) : std::nullopt});
      SimulationResult& out = results_[i];
      out.controller = r.controller->name();
      out.plant_model = P::kModelName;
      out.substeps = s.substeps;
      if (c.record) {
        if (!G::kOne) throw std::invalid_argument("a group of many runs records no series");
        begin_series(i);
      }
    }
  }

  // A period without a fault: the metrics, and the row where recorded. False when the row has
  // an internal signal that is not finite: the run stops there, failed.
  [[gnu::always_inline]] bool period(std::size_t i, long k, double t, const ReferenceSample& ref,
                                     const Sample<P>& s, const Run<P>& r, double u_cmd) {
    return account<G::kOne>(i, k, t, r.state.y_m, ref.x_m, u_cmd, r.u_applied,
                            [&] { return record_of(t, ref, s, r, u_cmd); });
  }

  // The period a run stopped in: its metrics and row (unless its command was not finite), and
  // its failure.
  [[gnu::noinline]] void stop(std::size_t i, long k, const PeriodRecord& r) {
    if (r.fault != Fault::command_not_finite) {
      account<true>(i, k, r.t_s, r.state.y_m, r.reference.x_m, r.u_cmd_V, r.u_V, [&] { return r; });
    }
    fail(i, k, r);
  }

  void interrupted(std::size_t i, double t) {
    results_[i].completed = false;
    results_[i].failure = "t = " + format_value(t) + " s: " + kInterruptedFailure;
  }

  /// The metrics into the results; the series sink told whether its run completed.
  void finish() {
    for (std::size_t i = 0; i < results_.size(); ++i) {
      results_[i].metrics = outs_[i].metrics.finish();
      if (outs_[i].step) outs_[i].step->finish(results_[i].metrics);
      if (series_ != nullptr && config(i).record) series_->end(results_[i].completed);
    }
  }

 private:
  const SimulationConfig& config(std::size_t i) const {
    return *group_.samples[group_.runs[i].sample].config;
  }

  // Period k of run i (x1 = y, x1d) into its metrics and, if `Recordable` and the period is
  // recorded, the row of record() (its record made only then): false when record() refused it.
  template <bool Recordable, class MakeRecord>
  [[gnu::always_inline]] bool account(std::size_t i, long k, double t, double y, double x1d,
                                      double u_cmd, double u, MakeRecord&& make_record) {
    RunOut& o = outs_[i];
    const double z1 = y - x1d;
    o.metrics.add(t, z1, u_cmd, u);
    if (o.step) [[unlikely]]
      o.step->add(t, y);
    if (Recordable && o.record_every > 0 && (k % o.record_every == 0 || k == group_.periods)) {
      return record(i, make_record(), z1);
    }
    return true;
  }

  void fail(std::size_t i, long k, const PeriodRecord& r) {
    const Sample<P>& s = group_.samples[group_.runs[i].sample];
    results_[i].not_finite_from_start =
        k == 0 && (r.fault == Fault::command_not_finite || r.fault == Fault::state_not_finite);
    results_[i].completed = false;
    results_[i].failure = fault_message(r.fault, r, s.plant->parameters(), s.config->period_s);
  }

  void begin_series(std::size_t i) {
    std::vector<std::string> names(std::begin(kFixedNames), std::end(kFixedNames));
    for (const char* n : group_.runs[i].controller->internal_names()) names.emplace_back(n);
    if (series_ != nullptr) {
      series_->begin(names);
      return;
    }
    TimeSeries& ts = results_[i].series;
    ts.names = std::move(names);
    ts.columns.resize(ts.names.size());
    const auto rows = static_cast<std::size_t>(group_.periods / config(i).record_every + 2);
    for (auto& column : ts.columns) column.reserve(rows);
  }

  // Run i fails at t: the first internal signal of its row that is not finite, named.
  [[gnu::cold, gnu::noinline]] void refuse_row(std::size_t i, double t,
                                               const Controller& controller) {
    const std::size_t width = kFixedColumns + controller.internal_names().size();
    std::size_t j = kFixedColumns;
    while (j + 1 < width && std::isfinite(row_[j])) ++j;
    results_[i].completed = false;
    results_[i].failure = "t = " + format_value(t) + " s: the controller's internal signal " +
                          controller.internal_names()[j - kFixedColumns] + " = " +
                          format_value(row_[j]) + " is not finite; run stopped";
  }

  // The row of period r, unless one of the controller's internal signals is not finite (a NaN
  // in a series is garbage, not data): then the run fails with the signal's name.
  [[gnu::noinline]] bool record(std::size_t i, const PeriodRecord& r, double z1) {
    const Controller& controller = *group_.runs[i].controller;
    const double fixed[kFixedColumns] = {
        r.t_s,     r.reference.x_m, r.state.y_m, r.state.v_m_per_s, r.x3_m_per_s2, z1,
        r.u_cmd_V, r.u_V,           r.f_N,       r.state.pL_Pa};
    std::copy(std::begin(fixed), std::end(fixed), row_.begin());
    const std::size_t width = kFixedColumns + controller.internal_names().size();
    bool finite = true;
    for (std::size_t j = kFixedColumns; j < width; ++j) {
      row_[j] = controller.internal(j - kFixedColumns);
      finite &= std::isfinite(row_[j]);
    }
    if (!finite) [[unlikely]] {
      refuse_row(i, r.t_s, controller);
      return false;
    }
    if (series_ != nullptr) {
      series_->row(std::span<const double>(row_.data(), width));
    } else {
      TimeSeries& ts = results_[i].series;
      for (std::size_t j = 0; j < width; ++j) ts.columns[j].push_back(row_[j]);
    }
    return true;
  }

  const G& group_;
  std::span<SimulationResult> results_;
  SeriesSink* series_;  // a group of one's, or nullptr
  struct RunOut {
    MetricsAccumulator metrics;
    long record_every;                            // 0: not recorded
    std::optional<StepResponseAccumulator> step;  // a step reference's response
  };
  std::vector<RunOut> outs_;
  std::array<double, kRowCapacity> row_{};
};

// The runs of a built group from t = 0 to the horizon, their results into `results` (by run).
template <class G>
void run_group(G& g, const Trajectory& trajectory, std::span<const ReferenceSample> reference,
               std::span<SimulationResult> results, SeriesSink* series = nullptr) {
  ResultSink<G> sink(g, trajectory, results, series);
  run_periods(g, trajectory, reference, sink);
  sink.finish();
}

// simulate() of one plant type: a group of one.
template <PlantConcept Plant>
SimulationResult run_closed_loop(const Plant& plant, const PlantParameters& nominal,
                                 Controller& controller, const Trajectory& trajectory,
                                 const Disturbance& disturbance, const SimulationConfig& cfg,
                                 const PrecomputedInputs* pre, SeriesSink* sink) {
  check_recorder_capacity(controller);
  Group<Plant, true> g;
  Controller* const one[] = {&controller};
  add_sample(g, plant, nominal, disturbance, cfg,
             resolve_substeps(cfg, plant.fastest_mode_rad_per_s()), one, pre);
  finish_group(g, false);
  SimulationResult result;
  run_group(g, trajectory, pre ? pre->reference : std::span<const ReferenceSample>(),
            std::span<SimulationResult>(&result, 1), sink);
  return result;
}

}  // namespace hyservo::detail
