#include "hyservo/scenario/plausibility.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <optional>
#include <utility>

namespace hyservo {
namespace {

std::string quantity(double v, const char* unit) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.4g %s", v, unit);
  return buf;
}

// The trajectory's own length keys with their values (none for tables of samples, a file or a
// multisine, whose reference is named as [trajectory]).
std::vector<std::pair<std::string, double>> length_keys(const Trajectory& t) {
  using Keys = std::vector<std::pair<std::string, double>>;
  return std::visit(
      [](const auto& x) -> Keys {
        using T = std::decay_t<decltype(x)>;
        if constexpr (std::is_same_v<T, SineRampTrajectory> ||
                      std::is_same_v<T, PointToPointTrajectory>) {
          return {{"amplitude_m", x.amplitude_m}};
        } else if constexpr (std::is_same_v<T, SineTrajectory> ||
                             std::is_same_v<T, ChirpTrajectory>) {
          return {{"amplitude_m", x.amplitude_m}, {"offset_m", x.offset_m}};
        } else if constexpr (std::is_same_v<T, ConstantTrajectory>) {
          return {{"position_m", x.position_m}};
        } else if constexpr (std::is_same_v<T, StepTrajectory>) {
          return {{"initial_m", x.initial_m}, {"final_m", x.final_m}};
        } else if constexpr (std::is_same_v<T, SquareTrajectory>) {
          return {{"low_m", x.low_m}, {"high_m", x.high_m}};
        } else {
          return {};
        }
      },
      t);
}

// The reference's key: its largest length key, or the table.
std::pair<std::string, std::string> reference_key(const Trajectory& t, double peak_m) {
  const auto keys = length_keys(t);
  if (keys.empty()) return {"[trajectory]", quantity(peak_m, "m") + " (its peak)"};
  const auto& k = *std::max_element(keys.begin(), keys.end(), [](const auto& a, const auto& b) {
    return std::abs(a.second) < std::abs(b.second);
  });
  return {"trajectory." + k.first, quantity(k.second, "m")};
}

struct Extremes {
  double peak_x_m = 0.0, min_x_m = 0.0, max_x_m = 0.0, peak_v_m_per_s = 0.0, peak_f_N = 0.0;
  double t_x_s = 0.0, t_v_s = 0.0, t_f_s = 0.0;
};

Extremes extremes(const Scenario& s) {
  const double T = s.simulation.period_s;
  const double periods = std::floor(s.simulation.horizon_s / T + 0.5);
  const auto n =
      static_cast<std::size_t>(std::min(periods, static_cast<double>(kPlausibilitySamples)));
  Extremes e;
  for (std::size_t i = 0; i <= n; ++i) {
    const double t =
        n == 0 ? 0.0 : s.simulation.horizon_s * static_cast<double>(i) / static_cast<double>(n);
    const ReferenceSample r = evaluate(s.trajectory, t);
    const double f = s.disturbance.force_N(t);
    if (i == 0 || r.x_m < e.min_x_m) e.min_x_m = r.x_m;
    if (i == 0 || r.x_m > e.max_x_m) e.max_x_m = r.x_m;
    auto peak = [t](double v, double& at_most, double& when) {
      if (std::abs(v) > at_most) {
        at_most = std::abs(v);
        when = t;
      }
    };
    peak(r.x_m, e.peak_x_m, e.t_x_s);
    peak(r.v_m_per_s, e.peak_v_m_per_s, e.t_v_s);
    peak(f, e.peak_f_N, e.t_f_s);
  }
  return e;
}

void check_lengths(const Scenario& s, const Extremes& e, std::vector<PlausibilityWarning>& out) {
  const auto [key, value] = reference_key(s.trajectory, e.peak_x_m);
  const EndStops& stops = s.actuator.end_stops;
  if (stops.active() && (e.min_x_m < stops.min_position_m || e.max_x_m > stops.max_position_m)) {
    out.push_back({key, value,
                   "the reference spans [" + quantity(e.min_x_m, "m") + ", " +
                       quantity(e.max_x_m, "m") + "], outside the end stops [" +
                       quantity(stops.min_position_m, "m") + ", " +
                       quantity(stops.max_position_m, "m") + "] ([plant.end_stops])"});
  } else if (e.peak_x_m > 1.0) {
    out.push_back({key, value,
                   "the reference reaches |x1d| = " + quantity(e.peak_x_m, "m") +
                       " at t = " + quantity(e.t_x_s, "s") +
                       ", beyond a metre (lengths are in metres: 20 mm is 0.020)"});
  }
}

void check_sampling(const Scenario& s, std::vector<PlausibilityWarning>& out) {
  const double T = s.simulation.period_s;
  const double nyquist = std::numbers::pi / T;
  const PlantParameters& p = s.true_parameters;
  const double fastest = fastest_mode_rad_per_s(p);
  if (nyquist < fastest) {
    out.push_back({"simulation.period_s", quantity(T, "s"),
                   "the Nyquist frequency pi/T_s = " + quantity(nyquist, "rad/s") +
                       " is below the plant's fastest mode " + quantity(fastest, "rad/s") +
                       " (the largest of omega_h, 4 beta_e C_l / V_t and B/m): the controller "
                       "cannot see it"});
  }
  const SpoolDynamics& spool = s.actuator.spool;
  if (spool.active() && nyquist < spool.omega_rad_per_s()) {
    out.push_back({"simulation.period_s", quantity(T, "s"),
                   "the Nyquist frequency pi/T_s = " + quantity(nyquist, "rad/s") +
                       " is below the spool's natural frequency 2 pi f_v = " +
                       quantity(spool.omega_rad_per_s(), "rad/s") + " ([plant.spool])"});
  }
}

void check_force(const Scenario& s, const Extremes& e, std::vector<PlausibilityWarning>& out) {
  const PlantParameters& p = s.true_parameters;
  const double stall = p.area_m2 * (p.supply_pressure_Pa - p.return_pressure_Pa);
  if (e.peak_f_N > stall) {
    out.push_back({"[[disturbance]]",
                   quantity(e.peak_f_N, "N") + " (its peak, t = " + quantity(e.t_f_s, "s") + ")",
                   "beyond the stall force A (P_s - P_r) = " + quantity(stall, "N") +
                       " (plant.area_m2, supply_pressure_Pa, return_pressure_Pa): no pressure "
                       "the valve can give holds it"});
  }
}

void check_speed(const Scenario& s, const Extremes& e, std::vector<PlausibilityWarning>& out) {
  if (s.plant_model != "linear") return;  // (5) is the true plant of the linear model only
  const double theta2 = theta_from(s.true_parameters).theta2;
  if (!(theta2 > 0.0)) return;
  const double no_load = s.simulation.u_sat_V / theta2;
  if (e.peak_v_m_per_s > no_load) {
    const auto key = reference_key(s.trajectory, e.peak_x_m).first;
    out.push_back(
        {key == "[trajectory]" ? key : "[trajectory]",
         quantity(e.peak_v_m_per_s, "m/s") + " (its peak speed, t = " + quantity(e.t_v_s, "s") +
             ")",
         "faster than the valve can follow at u_sat: u_sat / theta2 = " + quantity(no_load, "m/s") +
             " is the true plant's no-load speed at u_sat (design model (5))"});
  }
}

}  // namespace

std::vector<PlausibilityWarning> plausibility_warnings(const Scenario& s) {
  std::vector<PlausibilityWarning> out;
  const Extremes e = extremes(s);
  check_lengths(s, e, out);
  check_sampling(s, out);
  check_force(s, e, out);
  check_speed(s, e, out);
  return out;
}

}  // namespace hyservo
