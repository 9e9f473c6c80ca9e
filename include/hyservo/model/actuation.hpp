// What the design model (5) leaves out, as options on the valve-controlled cylinders: the servo
// valve's spool dynamics, Coulomb/Stribeck friction and the end stops of the stroke
// (docs/plants.md). The controllers keep their design model; these change only the true plant.
//
//   spool ([plant.spool]):     ẍ_v = ω_v² (u − x_v) − 2 ζ ω_v ẋ_v,  ω_v = 2π f_v,
//                              and the flow law of the valve model on sat(x_v) instead of u
//                              (sat: the spool's stroke, ±stroke_V in command volts; 0 = none)
//   friction ([plant.friction]): F_f(ẏ) = (F_C + F_S exp(−(ẏ/v_S)²)) tanh(ẏ/v_ε)
//                              on top of the viscous B ẏ of (1); v_ε regularises the sign
//   end stops ([plant.end_stops]): F_e = −k (y − y_max) − c ẏ beyond y_max (and likewise below
//                              y_min), a stiff spring-damper contact that only pushes
//
// so that the load equation (1) becomes m ÿ = P_L A − B ẏ − F_f(ẏ) − f(t) + F_e(y, ẏ).
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numbers>
#include <string>

#include "hyservo/core/fields.hpp"
#include "hyservo/model/plant.hpp"

namespace hyservo {

/// [plant.spool]: the spool as a second-order lag from the command to its position.
struct SpoolDynamics {
  double bandwidth_hz = 0.0;   ///< f_v; 0: no spool dynamics (x_v = u, the design model's valve)
  double damping_ratio = 0.7;  ///< ζ
  double stroke_V = 0.0;       ///< the spool's travel in command volts, |x_v| ≤ stroke; 0: none
  bool active() const noexcept { return bandwidth_hz > 0.0; }
  double omega_rad_per_s() const noexcept { return 2.0 * std::numbers::pi * bandwidth_hz; }
};

inline constexpr Field<SpoolDynamics> kSpoolFields[] = {
    {{"bandwidth_hz", "Hz", Range::non_negative(), kStructDefault,
      "f_v, the spool's natural frequency (0: none, the spool follows the command)"},
     &SpoolDynamics::bandwidth_hz},
    {{"damping_ratio", "", Range::positive(), kStructDefault, "zeta, the spool's damping ratio"},
     &SpoolDynamics::damping_ratio},
    {{"stroke_V", "V", Range::non_negative(), kStructDefault,
      "the spool's travel as a command: flow at |x_v| <= stroke_V only (0: unlimited)"},
     &SpoolDynamics::stroke_V}};

/// [plant.friction]: Coulomb and Stribeck friction, regularised at v_ε.
struct Friction {
  double coulomb_N = 0.0;                         ///< F_C
  double stribeck_N = 0.0;                        ///< F_S, the breakaway force above F_C
  double stribeck_velocity_m_per_s = 0.01;        ///< v_S
  double regularization_velocity_m_per_s = 1e-4;  ///< v_ε
  bool active() const noexcept { return coulomb_N > 0.0 || stribeck_N > 0.0; }
};

inline constexpr Field<Friction> kFrictionFields[] = {
    {{"coulomb_N", "N", Range::non_negative(), kStructDefault, "F_C, the Coulomb friction force"},
     &Friction::coulomb_N},
    {{"stribeck_N", "N", Range::non_negative(), kStructDefault,
      "F_S, the static (breakaway) force above F_C, decaying with speed"},
     &Friction::stribeck_N},
    {{"stribeck_velocity_m_per_s", "m/s", Range::positive(), kStructDefault,
      "v_S, the speed over which the Stribeck part decays"},
     &Friction::stribeck_velocity_m_per_s},
    {{"regularization_velocity_m_per_s", "m/s", Range::positive(), kStructDefault,
      "v_eps, the tanh's width in place of sign(v): below it friction acts as viscous"},
     &Friction::regularization_velocity_m_per_s}};

/// [plant.end_stops]: the ends of the stroke as stiff contacts.
struct EndStops {
  double min_position_m = -std::numeric_limits<double>::infinity();  ///< y_min
  double max_position_m = std::numeric_limits<double>::infinity();   ///< y_max
  double stiffness_N_per_m = 1e8;                                    ///< k
  double damping_N_s_per_m = 1e5;                                    ///< c
  bool active() const noexcept {
    return std::isfinite(min_position_m) || std::isfinite(max_position_m);
  }
};

/// A table that gives one end only has the other at ±10 m, the end of the keys' range (EndStops{}
/// has none: no table, no end stops).
inline constexpr Field<EndStops> kEndStopFields[] = {
    {{"min_position_m", "m", Range::closed(-10.0, 10.0), -10.0,
      "y_min, the lower end of the stroke"},
     &EndStops::min_position_m},
    {{"max_position_m", "m", Range::closed(-10.0, 10.0), 10.0,
      "y_max, the upper end of the stroke"},
     &EndStops::max_position_m},
    {{"stiffness_N_per_m", "N/m", Range::positive(), kStructDefault, "k, the contact's stiffness"},
     &EndStops::stiffness_N_per_m},
    {{"damping_N_s_per_m", "N*s/m", Range::non_negative(), kStructDefault,
      "c, the contact's damping (while in contact and pressing in)"},
     &EndStops::damping_N_s_per_m}};

/// Everything of the true plant that the design model leaves out.
struct ActuatorOptions {
  SpoolDynamics spool;
  Friction friction;
  EndStops end_stops;
  bool any() const noexcept { return spool.active() || friction.active() || end_stops.active(); }
};

/// F_f(ẏ) of the friction model [N] (0 when inactive).
inline double friction_force_N(const Friction& f, double v) noexcept {
  if (!f.active()) return 0.0;
  const double sign = std::tanh(v / f.regularization_velocity_m_per_s);
  if (f.stribeck_N == 0.0) return f.coulomb_N * sign;  // no exp for Coulomb alone
  const double s = v / f.stribeck_velocity_m_per_s;
  return (f.coulomb_N + f.stribeck_N * std::exp(-s * s)) * sign;
}

/// F_e(y, ẏ) of the end stops [N]: 0 inside the stroke; beyond an end the spring pushes back and
/// the damper resists moving further in (it never pulls the piston into the stop).
inline double end_stop_force_N(const EndStops& e, double y, double v) noexcept {
  if (y > e.max_position_m) {
    return -e.stiffness_N_per_m * (y - e.max_position_m) -
           (v > 0.0 ? e.damping_N_s_per_m * v : 0.0);
  }
  if (y < e.min_position_m) {
    return e.stiffness_N_per_m * (e.min_position_m - y) - (v < 0.0 ? e.damping_N_s_per_m * v : 0.0);
  }
  return 0.0;
}

/// The fastest time scale the options add [rad/s] (for the default RK4 substeps): ω_v, the
/// friction's slope at rest over the mass, (F_C + F_S)/(v_ε m), and the stops' √(k/m) and c/m.
double actuator_fastest_mode_rad_per_s(const ActuatorOptions& o, double mass_kg) noexcept;
/// The active options' time scales and the keys that set them ("[plant.friction] (F_C + F_S) /
/// (v_eps m) = … 1/s from coulomb_N = …, …"), for messages; empty when none is active.
std::string actuator_stiffness_text(const ActuatorOptions& o, double mass_kg);

/// A valve-controlled cylinder (LinearValvePlant, OrificeValvePlant, SingleRodPlant: any plant
/// whose first two states are y and ẏ) with the options: its state followed by (x_v, ẋ_v). The
/// base model's own equations give its states, with the spool's opening in place of u and
/// f + F_f − F_e in place of f, so with every option inactive they follow the base model exactly
/// (the spool states stay 0).
template <class Base>
class ActuatedPlant {
 public:
  static constexpr std::size_t kBaseStates = Base::kStates;
  static constexpr std::size_t kStates = kBaseStates + 2;
  using State = std::array<double, kStates>;
  using BaseState = typename Base::State;
  static constexpr const char* kModelName = Base::kModelName;

  ActuatedPlant(Base base, const ActuatorOptions& options)
      : base_(std::move(base)), o_(options), omega_v_(options.spool.omega_rad_per_s()) {}

  const PlantParameters& parameters() const noexcept { return base_.parameters(); }
  const ActuatorOptions& options() const noexcept { return o_; }
  const Base& base() const noexcept { return base_; }

  /// The valve opening the flow law sees: u, or the spool's position within its stroke.
  double valve_opening_V(const State& x, double u_V) const noexcept {
    if (!o_.spool.active()) return u_V;
    const double s = o_.spool.stroke_V;
    const double xv = x[kBaseStates];
    return s > 0.0 ? std::clamp(xv, -s, s) : xv;
  }
  /// The force the base model's f stands for: the disturbance, friction, minus the stops.
  double effective_force_N(const State& x, double f_N) const noexcept {
    return f_N + friction_force_N(o_.friction, x[1]) - end_stop_force_N(o_.end_stops, x[0], x[1]);
  }

  State derivative(const State& x, double u_V, double f_N, double t_s) const noexcept {
    const BaseState d =
        base_.derivative(head(x), valve_opening_V(x, u_V), effective_force_N(x, f_N), t_s);
    State out{};
    std::copy(d.begin(), d.end(), out.begin());
    if (o_.spool.active()) {
      const double xv = x[kBaseStates], vv = x[kBaseStates + 1];
      out[kBaseStates] = vv;
      out[kBaseStates + 1] =
          omega_v_ * omega_v_ * (u_V - xv) - 2.0 * o_.spool.damping_ratio * omega_v_ * vv;
    }
    return out;
  }
  PlantOutputs outputs(const State& x) const noexcept { return base_.outputs(head(x)); }
  double acceleration(const State& x, double f_N) const noexcept {
    return base_.acceleration(head(x), effective_force_N(x, f_N));
  }
  State state_from(const PlantState& s) const noexcept {
    const BaseState b = base_.state_from(s);
    State out{};
    std::copy(b.begin(), b.end(), out.begin());
    return out;
  }
  double fastest_mode_rad_per_s() const noexcept {
    return std::max(base_.fastest_mode_rad_per_s(),
                    actuator_fastest_mode_rad_per_s(o_, base_.parameters().mass_kg));
  }
  /// What sets fastest_mode_rad_per_s(): the base model's time scales, then the options'.
  std::string stiffness_text() const {
    std::string base;
    if constexpr (requires { base_.stiffness_text(); }) {
      base = base_.stiffness_text();
    } else {
      base = plant_stiffness_text(base_.parameters());
    }
    const std::string options = actuator_stiffness_text(o_, base_.parameters().mass_kg);
    return options.empty() ? base : options + "; the cylinder's: " + base;
  }
  bool within_envelope(const State& x) const noexcept {
    if constexpr (requires { base_.within_envelope(BaseState{}); }) {
      return base_.within_envelope(head(x));
    } else {
      return true;
    }
  }

 private:
  static BaseState head(const State& x) noexcept {
    BaseState b{};
    std::copy(x.begin(), x.begin() + kBaseStates, b.begin());
    return b;
  }
  Base base_;
  ActuatorOptions o_;
  double omega_v_;
};

static_assert(PlantConcept<ActuatedPlant<LinearValvePlant>> &&
              PlantConcept<ActuatedPlant<OrificeValvePlant>>);

}  // namespace hyservo
