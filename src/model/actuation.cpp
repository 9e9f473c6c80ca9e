#include "hyservo/model/actuation.hpp"

#include <algorithm>
#include <cmath>

namespace hyservo {

double actuator_fastest_mode_rad_per_s(const ActuatorOptions& o, double mass_kg) noexcept {
  double w = 0.0;
  if (o.spool.active()) {
    // The spool's faster pole: |s| = ω_v for ζ ≤ 1, ω_v (ζ + √(ζ² − 1)) for an overdamped one.
    const double z = o.spool.damping_ratio;
    w = std::max(w, o.spool.omega_rad_per_s() * (z <= 1.0 ? 1.0 : z + std::sqrt(z * z - 1.0)));
  }
  if (o.friction.active()) {
    // dF_f/dẏ at rest, (F_C + F_S)/v_ε, over the mass: the regularised friction's pole.
    w = std::max(w, (o.friction.coulomb_N + o.friction.stribeck_N) /
                        (o.friction.regularization_velocity_m_per_s * mass_kg));
  }
  if (o.end_stops.active()) {
    const double k = o.end_stops.stiffness_N_per_m, c = o.end_stops.damping_N_s_per_m;
    w = std::max({w, std::sqrt(k / mass_kg), c / mass_kg});
  }
  return w;
}

std::string actuator_stiffness_text(const ActuatorOptions& o, double mass_kg) {
  std::string out;
  auto add = [&](const std::string& part) { out += (out.empty() ? "" : "; ") + part; };
  if (o.spool.active()) {
    add("[plant.spool] omega_v = 2 pi bandwidth_hz = " + format_number(o.spool.omega_rad_per_s()) +
        " rad/s (damping_ratio = " + format_number(o.spool.damping_ratio) + ")");
  }
  if (o.friction.active()) {
    const Friction& f = o.friction;
    add("[plant.friction] (F_C + F_S) / (v_eps m) = " +
        format_number((f.coulomb_N + f.stribeck_N) /
                      (f.regularization_velocity_m_per_s * mass_kg)) +
        " 1/s from coulomb_N = " + format_number(f.coulomb_N) +
        ", stribeck_N = " + format_number(f.stribeck_N) +
        ", regularization_velocity_m_per_s = " + format_number(f.regularization_velocity_m_per_s));
  }
  if (o.end_stops.active()) {
    const EndStops& e = o.end_stops;
    add("[plant.end_stops] sqrt(k / m) = " +
        format_number(std::sqrt(e.stiffness_N_per_m / mass_kg)) +
        " rad/s, c / m = " + format_number(e.damping_N_s_per_m / mass_kg) +
        " 1/s from stiffness_N_per_m = " + format_number(e.stiffness_N_per_m) +
        ", damping_N_s_per_m = " + format_number(e.damping_N_s_per_m));
  }
  return out;
}

}  // namespace hyservo
