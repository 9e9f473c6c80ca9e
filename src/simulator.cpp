#include "hyservo/simulator.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>

namespace hyservo {
namespace {

// Fixed signals, in this order, before the controller's internals.
enum Column : std::size_t { kTime, kX1d, kX1, kX2, kX3, kZ1, kUcmd, kU, kF, kPL, kFixedColumns };
constexpr const char* kFixedNames[kFixedColumns] = {"time_s",      "x1d_m", "x1_m",    "x2_m_per_s",
                                                    "x3_m_per_s2", "z1_m",  "u_cmd_V", "u_V",
                                                    "f_N",         "pL_Pa"};

std::string format_value(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.9g", v);
  return buf;
}

class MetricsAccumulator {
 public:
  MetricsAccumulator(double horizon_s, double u_sat_V, std::optional<std::pair<double, double>> w)
      : final_from_s_(horizon_s - 5.0), u_sat_V_(u_sat_V), window_(w) {
    if (window_) {
      m_.max_abs_error_disturbance_m = 0.0;
      m_.max_abs_error_before_disturbance_m = 0.0;
    }
  }
  void add(double t, double z1, double u_cmd, double u) noexcept {
    const double e = std::fabs(z1);
    m_.max_abs_error_m = std::max(m_.max_abs_error_m, e);
    sum_sq_ += z1 * z1;
    if (t >= final_from_s_) m_.max_abs_error_final_m = std::max(m_.max_abs_error_final_m, e);
    if (window_ && t >= window_->first && t <= window_->second + 0.5) {
      *m_.max_abs_error_disturbance_m = std::max(*m_.max_abs_error_disturbance_m, e);
    }
    if (window_ && t < window_->first) {
      *m_.max_abs_error_before_disturbance_m = std::max(*m_.max_abs_error_before_disturbance_m, e);
    }
    m_.max_abs_u_cmd_V = std::max(m_.max_abs_u_cmd_V, std::fabs(u_cmd));
    m_.max_abs_u_V = std::max(m_.max_abs_u_V, std::fabs(u));
    const bool saturated = std::fabs(u_cmd) > u_sat_V_;
    if (saturated) {
      ++saturated_;
      if (!m_.first_saturation_s) m_.first_saturation_s = t;
    }
    if (window_) {
      if (t < window_->first) {
        ++before_;
        if (saturated) ++saturated_before_;
      } else if (t <= window_->second + 0.5) {
        ++during_;
        if (saturated) ++saturated_during_;
      }
    }
    ++m_.periods;
  }
  Metrics finish() const {
    Metrics m = m_;
    if (m.periods > 0) {
      m.rms_error_m = std::sqrt(sum_sq_ / static_cast<double>(m.periods));
      m.saturated_fraction = static_cast<double>(saturated_) / static_cast<double>(m.periods);
    }
    if (window_) {
      auto share = [](long n, long of) {
        return of > 0 ? static_cast<double>(n) / static_cast<double>(of) : 0.0;
      };
      m.saturated_fraction_disturbance = share(saturated_during_, during_);
      m.saturated_fraction_before_disturbance = share(saturated_before_, before_);
    }
    return m;
  }

 private:
  double final_from_s_;
  double u_sat_V_;
  std::optional<std::pair<double, double>> window_;
  Metrics m_;
  double sum_sq_ = 0.0;
  long saturated_ = 0;
  long before_ = 0, saturated_before_ = 0, during_ = 0, saturated_during_ = 0;
};

bool finite(const PlantState& x) noexcept {
  return std::isfinite(x.y_m) && std::isfinite(x.v_m_per_s) && std::isfinite(x.pL_Pa);
}

template <class Plant>
SimulationResult run(const Plant& plant, const PlantParameters& nominal, Controller& controller,
                     const Trajectory& trajectory, const Disturbance& disturbance,
                     const SimulationConfig& cfg, const char* model_name) {
  const PlantParameters& truth = plant.parameters();
  const int substeps = cfg.substeps > 0 ? cfg.substeps : default_substeps(truth, cfg.period_s);
  const double h = cfg.period_s / substeps;
  const long periods = std::lround(cfg.horizon_s / cfg.period_s);

  SimulationResult result;
  result.controller = controller.name();
  result.plant_model = model_name;
  result.substeps = substeps;

  const auto internals = controller.internal_names();
  TimeSeries& ts = result.series;
  if (cfg.record) {
    for (const char* n : kFixedNames) ts.names.emplace_back(n);
    for (const char* n : internals) ts.names.emplace_back(n);
    ts.columns.resize(ts.names.size());
    const std::size_t rows = static_cast<std::size_t>(periods / cfg.record_every + 2);
    for (auto& c : ts.columns) c.reserve(rows);
  }

  MetricsAccumulator metrics(cfg.horizon_s, cfg.u_sat_V, disturbance.window());
  controller.reset();
  PlantState x = cfg.initial;

  for (long k = 0; k <= periods; ++k) {
    const double t = static_cast<double>(k) * cfg.period_s;
    const ReferenceSample ref = evaluate(trajectory, t);
    const double f = disturbance.evaluate(t).f_N;
    const double x3 = cfg.acceleration == AccelerationMeasurement::true_state
                          ? load_acceleration(truth, x, f)
                          : load_acceleration(nominal, x, 0.0);
    const double u_cmd = controller.step(Measurement{x.y_m, x.v_m_per_s, x3}, ref);
    if (!std::isfinite(u_cmd)) {
      result.completed = false;
      result.failure = "t = " + format_value(t) + " s: u_cmd_V = " + format_value(u_cmd) +
                       " is not finite; run stopped";
      break;
    }
    const double u = std::clamp(u_cmd, -cfg.u_sat_V, cfg.u_sat_V);
    const double z1 = x.y_m - ref.x_m;
    metrics.add(t, z1, u_cmd, u);

    if (cfg.record && (k % cfg.record_every == 0 || k == periods)) {
      const double row[kFixedColumns] = {t,  ref.x_m, x.y_m, x.v_m_per_s, x3,
                                         z1, u_cmd,   u,     f,           x.pL_Pa};
      for (std::size_t i = 0; i < kFixedColumns; ++i) ts.columns[i].push_back(row[i]);
      for (std::size_t i = 0; i < internals.size(); ++i) {
        ts.columns[kFixedColumns + i].push_back(controller.internal(i));
      }
    }
    if (k == periods) break;

    for (int s = 0; s < substeps; ++s) {
      x = rk4_step(plant, x, u, disturbance, t + s * h, h);
    }
    const double t_next = static_cast<double>(k + 1) * cfg.period_s;
    if (!finite(x)) {
      result.completed = false;
      result.failure = "t = " + format_value(t_next) +
                       " s: plant state is not finite (x1_m = " + format_value(x.y_m) +
                       ", x2_m_per_s = " + format_value(x.v_m_per_s) +
                       ", pL_Pa = " + format_value(x.pL_Pa) + "); run stopped";
      break;
    }
    if constexpr (std::is_same_v<Plant, OrificeValvePlant>) {
      if (!plant.within_envelope(x)) {
        result.completed = false;
        result.failure = "t = " + format_value(t_next) + " s: pL_Pa = " + format_value(x.pL_Pa) +
                         " puts a chamber pressure outside (P_r, P_s) = (" +
                         format_value(truth.return_pressure_Pa) + ", " +
                         format_value(truth.supply_pressure_Pa) +
                         ") Pa (Assumption 1: |P_L| < P_s - P_r); run stopped";
        break;
      }
    }
  }
  result.metrics = metrics.finish();
  return result;
}

}  // namespace

int default_substeps(const PlantParameters& p, double period_s) noexcept {
  const double n = std::ceil(period_s * hydraulic_natural_frequency_rad_per_s(p) / 0.05);
  return n < 1.0 ? 1 : static_cast<int>(n);
}

void SimulationConfig::validate() const {
  auto fail = [](const std::string& key, double v, const char* expected) {
    throw std::invalid_argument("simulation " + key + " = " + format_value(v) +
                                " is out of range: expected " + expected);
  };
  if (!(std::isfinite(period_s) && period_s > 0.0)) fail("period_s", period_s, "> 0");
  if (!(std::isfinite(horizon_s) && horizon_s > 0.0)) fail("horizon_s", horizon_s, "> 0");
  if (horizon_s / period_s > 1e9) {
    fail("horizon_s", horizon_s, "at most 1e9 controller periods (horizon_s / period_s)");
  }
  if (substeps < 0 || substeps > 10000) fail("substeps", substeps, "0 (automatic) to 10000");
  if (!(std::isfinite(u_sat_V) && u_sat_V > 0.0)) fail("u_sat_V", u_sat_V, "> 0");
  if (record_every < 1) fail("record_every", record_every, ">= 1");
}

const std::vector<double>& TimeSeries::signal(const std::string& name) const {
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (names[i] == name) return columns[i];
  }
  throw std::out_of_range("no signal named '" + name + "'");
}

bool TimeSeries::has(const std::string& name) const noexcept {
  return std::find(names.begin(), names.end(), name) != names.end();
}

SimulationResult simulate(const PlantModel& true_plant, const PlantParameters& nominal,
                          Controller& controller, const Trajectory& trajectory,
                          const Disturbance& disturbance, const SimulationConfig& config) {
  config.validate();
  nominal.validate();
  return std::visit(
      [&](const auto& plant) {
        return run(plant, nominal, controller, trajectory, disturbance, config,
                   plant_model_name(true_plant));
      },
      true_plant);
}

}  // namespace hyservo
