// Plant models of the valve-controlled cylinder, paper (1)–(3). Each model is immutable; the
// state is passed in and the derivative returned: (state, u, f, t) → ẋ.
//
//   load (1):      m ÿ = P_L A − B ẏ − f(t)
//   pressure (2):  (V_t / 4β_e) Ṗ_L = Q_L − A ẏ − C_l P_L + Q_d        (Q_d = 0 here)
//   flow:          linear (3):  Q_L = k_g u − k_c P_L, with k_t = k_c + C_l
//                  orifice:     Q_L = k_q u sqrt(P_s − P_r − sign(u) P_L), leakage k_t P_L
#pragma once

#include <variant>

#include "hyservo/parameters.hpp"

namespace hyservo {

/// Physical state of the cylinder: position, velocity, load pressure.
struct PlantState {
  double y_m = 0.0;
  double v_m_per_s = 0.0;
  double pL_Pa = 0.0;
};

/// Time derivative of PlantState.
struct PlantDerivative {
  double dy = 0.0;   ///< m/s
  double dv = 0.0;   ///< m/s²
  double dpL = 0.0;  ///< Pa/s
};

/// Linear flow model (3). With k_t = k_c + C_l this is exactly the design model (5) in the
/// coordinates x1 = y, x2 = ẏ, x3 = ÿ (tested: the integrator-form identity holds to rounding).
/// Note: differentiating (1) gives δ(t) = Q_d/k_g − k_t f/(A k_g) − V_t ḟ/(4 A k_g β_e); the
/// paper prints + for the ḟ term (docs/paper-reproduction.md).
class LinearValvePlant {
 public:
  explicit LinearValvePlant(const PlantParameters& p);
  const PlantParameters& parameters() const noexcept { return p_; }
  PlantDerivative derivative(const PlantState& x, double u_V, double f_N,
                             double t_s) const noexcept;
  /// Load flow Q_L [m³/s] of the valve at command u and load pressure P_L (leakage excluded).
  double load_flow_m3_per_s(double u_V, double pL_Pa) const noexcept;

 private:
  PlantParameters p_;
  double pressure_gain_;  // 4 β_e / V_t
};

/// Critically centred, matched and symmetric 4-way valve with a square-root orifice law,
/// Q_L = k_q u sqrt(P_s − P_r − sign(u) P_L), and the cylinder leakage k_t P_L.
///
/// Relation to the linear model: at zero load pressure ∂Q_L/∂u = k_q sqrt(P_s − P_r), so the
/// model is built from the linear gain as k_q = k_g / sqrt(P_s − P_r) [m³/(s·V·Pa^½)]: both
/// models have the same flow gain at P_L = 0. The valve's own flow-pressure coefficient
/// k_c = ∂Q_L/∂P_L is zero at u = 0 for a critically centred valve, so k_t is read as C_l here.
///
/// Chamber pressures (symmetric cylinder, equal volumes): P_1 = (P_s + P_r + P_L)/2,
/// P_2 = (P_s + P_r − P_L)/2. Assumption 1 (P_r < P_1, P_2 < P_s) is |P_L| < P_s − P_r;
/// `within_envelope` tests it and the simulator stops a run that leaves it. Inside `derivative`
/// the square-root argument is clamped at 0 so that a Runge–Kutta stage beyond the envelope
/// stays finite until the check stops the run.
class OrificeValvePlant {
 public:
  explicit OrificeValvePlant(const PlantParameters& p);
  const PlantParameters& parameters() const noexcept { return p_; }
  double orifice_coefficient() const noexcept { return kq_; }
  PlantDerivative derivative(const PlantState& x, double u_V, double f_N,
                             double t_s) const noexcept;
  double load_flow_m3_per_s(double u_V, double pL_Pa) const noexcept;
  double chamber1_pressure_Pa(double pL_Pa) const noexcept;
  double chamber2_pressure_Pa(double pL_Pa) const noexcept;
  bool within_envelope(const PlantState& x) const noexcept;

 private:
  PlantParameters p_;
  double pressure_gain_;  // 4 β_e / V_t
  double kq_;             // k_g / sqrt(P_s − P_r)
  double pressure_span_;  // P_s − P_r
};

using PlantModel = std::variant<LinearValvePlant, OrificeValvePlant>;

/// "linear" or "orifice".
const char* plant_model_name(const PlantModel& m) noexcept;

/// The true acceleration ÿ = (P_L A − B ẏ − f)/m of (1) for parameters p.
double load_acceleration(const PlantParameters& p, const PlantState& x, double f_N) noexcept;

}  // namespace hyservo
