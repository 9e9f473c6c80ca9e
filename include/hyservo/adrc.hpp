// Linear active disturbance rejection control (ADRC) with a model-assisted extended state
// observer on the integrator chain of the design model (7). Registered as "adrc".
// Derivation in docs/controllers.md.
#pragma once

#include <optional>

#include "hyservo/controller.hpp"
#include "hyservo/fields.hpp"

namespace hyservo {

/// Gao's bandwidth parameterisation: the controller's poles all at −ω_c, the observer's at −ω_o
/// (rule, docs/controllers.md: ω_c = ω_h / 10 as the PID baseline's crossover, ω_o = 4 ω_c).
struct AdrcGains {
  double omega_c_rad_per_s = 100.0;  ///< controller bandwidth ω_c
  double omega_o_rad_per_s = 400.0;  ///< observer bandwidth ω_o
  void validate() const;
};

/// [controllers.adrc]: both bandwidths required.
inline constexpr Field<AdrcGains> kAdrcGainFields[] = {
    {{"omega_c_rad_per_s", "rad/s", Range::positive(), std::nullopt,
      "omega_c, controller bandwidth: the tracking error's poles at -omega_c", TuneScale::log},
     &AdrcGains::omega_c_rad_per_s},
    {{"omega_o_rad_per_s", "rad/s", Range::positive(), std::nullopt,
      "omega_o, observer bandwidth: the observer's poles at -omega_o", TuneScale::log},
     &AdrcGains::omega_o_rad_per_s}};

/// The extended state observer of the x3 channel of (7), written ẋ3 = v + f with the known
/// part v = b0 (u − θ2n x2 − θ3n x3), b0 = 1/θ1n, and the total disturbance f (Δ/θ1n plus
/// every model error) as the extra state:
///   ẑ3' = v + ẑf + 2 ω_o (x3 − ẑ3),   ẑf' = ω_o² (x3 − ẑ3)
/// (both poles at −ω_o). x1, x2, x3 are measured as for every hyservo controller, so the
/// observer needs only the x3 channel; an observer of x1 alone would rebuild x2, x3 from the
/// encoder and amplify its quantisation by ω_o³.
/// Discretisation: exact for inputs held over the period (zero-order hold, as the discrete ESO
/// of Miklosovic, Radke, Gao 2006): z_{k+1} = Φ z_k + G (B v_k + L x3_k) with
///   Φ = e^{AT},  G = ∫0^T e^{Aσ} dσ,
/// in closed form for the double pole (N = A + ω_o I, N² = 0, e^{Aσ} = e^{−ω_o σ}(I + N σ)):
///   Φ = e^{−ω_o T}(I + N T),  G = g1 I + g2 N,  g1 = (1 − e^{−ω_o T})/ω_o,
///   g2 = (1 − e^{−ω_o T}(1 + ω_o T))/ω_o² (by its series where ω_o T is small).
/// Stable for every ω_o T (poles e^{−ω_o T}), with no step-size condition as forward Euler has.
/// Holding x2 and x3 too (not only u, which the valve does hold) is a choice: the observer then
/// counts what the hold does to the plant over a period (the known part's change, on average
/// (θ2n/θ1n)(T/2) x3) as disturbance, and the control law cancels it. A first-order hold of x2,
/// x3 estimates the continuous-time f more closely but leaves the hold to the feedback: on the
/// consistent Case 1 the error before the disturbance was then 50 × larger (0.0126 mm against
/// 0.00025 mm), so the zero-order hold it is.
class ExtendedStateObserver {
 public:
  ExtendedStateObserver(double omega_o_rad_per_s, double period_s) noexcept;
  /// ẑ3 = x3, ẑf = 0.
  void reset(double x3_m_per_s2) noexcept;
  /// One period with v [m/s³] and x3 [m/s²] held over it.
  void advance(double v_m_per_s3, double x3_m_per_s2) noexcept;
  double x3_hat() const noexcept { return z3_; }
  double f_hat() const noexcept { return zf_; }

 private:
  double phi_[2][2];
  double g_[2][2];
  double l1_, l2_;
  double z3_ = 0.0, zf_ = 0.0;
};

/// ADRC on (7): with e = x − x_d (e1 = z1, e2 = ż1, e3 = z̈1),
///   u0 = x⃛1d − 3 ω_c e3 − 3 ω_c² e2 − ω_c³ e1   ((s + ω_c)³ for the error),
///   u  = θ1n (u0 − ẑf) + θ2n x2 + θ3n x3.
/// At each step the observer is advanced over the period just past with the input the valve
/// really got over it (the applied, clipped u_{k−1}, so that it does not wind up) and the
/// measurement at its start; u_k uses ẑf,k (the one-step prediction).
class AdrcController final : public Controller {
 public:
  AdrcController(const Theta& nominal, const AdrcGains& gains, double period_s);
  const char* name() const noexcept override { return "adrc"; }
  void reset() noexcept override;
  double step(const Measurement& y, const ReferenceSample& r) noexcept override;
  std::span<const char* const> internal_names() const noexcept override;
  double internal(std::size_t i) const noexcept override;
  /// Several of them stepped together (ControllerLanes), step() inlined.
  std::unique_ptr<ControllerLanes> lanes(std::span<Controller* const> group) const override;

  const ExtendedStateObserver& observer() const noexcept { return observer_; }

 private:
  Theta nominal_;
  AdrcGains gains_;
  ExtendedStateObserver observer_;
  double x2_previous_ = 0.0, x3_previous_ = 0.0;
  bool first_ = true;
};

}  // namespace hyservo
