// Linear active disturbance rejection control (ADRC) with a model-assisted extended state
// observer on the integrator chain of the design model (7). Registered as "adrc".
// Derivation in docs/controllers.md.
#pragma once

#include <array>
#include <optional>

#include "hyservo/control/law.hpp"
#include "hyservo/core/fields.hpp"

namespace hyservo {

/// Gao's bandwidth parameterisation: the controller's poles all at −ω_c, the observer's at −ω_o
/// (rule, docs/controllers.md: ω_c = ω_h / 10 as the PID baseline's crossover, ω_o = ω_h).
struct AdrcGains {
  double omega_c_rad_per_s = 0.0;  ///< controller bandwidth ω_c
  double omega_o_rad_per_s = 0.0;  ///< observer bandwidth ω_o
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
/// x3 estimates the continuous-time f more closely but leaves the hold to the feedback, which made
/// the error before the disturbance on the consistent Case 1 many times larger (the zero-order
/// hold gives 0.00015 mm: `hyservo run scenarios/consistent-case1.toml --controller adrc`,
/// max_abs_error_before_disturbance_m), so the zero-order hold it is.
/// Φ and G row by row (Φ = (φ00, φ01, φ10, φ11)) and L = (l1, l2) = (2 ω_o, ω_o²).
struct EsoMap {
  std::array<double, 4> phi{}, g{};
  double l1 = 0.0, l2 = 0.0;
};

/// One period of the observer: z ← Φ z + G (B v + L x3), over T.
template <class T>
inline void eso_advance(const std::array<T, 4>& phi, const std::array<T, 4>& g, T l1, T l2, T& z3,
                        T& zf, T v_m_per_s3, T x3_m_per_s2) noexcept {
  const T b0 = v_m_per_s3 + l1 * x3_m_per_s2;  // B v + L x3
  const T b1 = l2 * x3_m_per_s2;
  const T z3_next = phi[0] * z3 + phi[1] * zf + g[0] * b0 + g[1] * b1;
  const T zf_next = phi[2] * z3 + phi[3] * zf + g[2] * b0 + g[3] * b1;
  z3 = z3_next;
  zf = zf_next;
}

class ExtendedStateObserver {
 public:
  ExtendedStateObserver(double omega_o_rad_per_s, double period_s) noexcept;
  /// ẑ3 = x3, ẑf = 0.
  void reset(double x3_m_per_s2) noexcept;
  /// One period with v [m/s³] and x3 [m/s²] held over it.
  void advance(double v_m_per_s3, double x3_m_per_s2) noexcept;
  double x3_hat() const noexcept { return z3_; }
  double f_hat() const noexcept { return zf_; }
  const EsoMap& map() const noexcept { return map_; }

 private:
  EsoMap map_;
  double z3_ = 0.0, zf_ = 0.0;
};

/// ADRC on (7): with e = x − x_d (e1 = z1, e2 = ż1, e3 = z̈1),
///   u0 = x⃛1d − 3 ω_c e3 − 3 ω_c² e2 − ω_c³ e1   ((s + ω_c)³ for the error),
///   u  = θ1n (u0 − ẑf) + θ2n x2 + θ3n x3.
/// At each step the observer is advanced over the period just past with the input the valve
/// really got over it (the applied, clipped u_{k−1}, so that it does not wind up) and the
/// measurement at its start; u_k uses ẑf,k (the one-step prediction). At the first step after
/// reset the observer starts at ẑ3 = x3, ẑf = 0 instead.
template <class T>
struct AdrcLaw {
  struct Params {
    T theta1, theta2, theta3;  // the nominal model
    T omega_c;                 // ω_c [rad/s]
    std::array<T, 4> phi, g;   // the observer's map (EsoMap)
    T l1, l2;
    template <class F, class... S>
    static constexpr void each(F&& f, S&... s) {
      (f(s.theta1...), f(s.theta2...), f(s.theta3...), f(s.omega_c...), f(s.phi...));
      (f(s.g...), f(s.l1...), f(s.l2...));
    }
  };
  struct State {
    T z3, zf;                    // ẑ3, ẑf
    T x2_previous, x3_previous;  // the measurement the observer advances from
    T first;                     // 1 until the first step, then 0
    template <class F, class... S>
    static constexpr void each(F&& f, S&... s) {
      (f(s.z3...), f(s.zf...), f(s.x2_previous...), f(s.x3_previous...), f(s.first...));
    }
  };

  static T step(const Params& p, State& s, const MeasurementOf<T>& y,
                const ReferenceSample& r) noexcept {
    const T zero = law::splat<T>(0.0);
    const T known =
        (y.u_applied_V - p.theta2 * s.x2_previous - p.theta3 * s.x3_previous) / p.theta1;
    T z3 = s.z3, zf = s.zf;
    eso_advance<T>(p.phi, p.g, p.l1, p.l2, z3, zf, known, s.x3_previous);
    const law::Mask<T> first = s.first > zero;
    s.z3 = law::select(first, y.x3_m_per_s2, z3);
    s.zf = law::select(first, zero, zf);
    s.first = zero;
    s.x2_previous = y.x2_m_per_s;
    s.x3_previous = y.x3_m_per_s2;
    const T w = p.omega_c;
    const T e1 = y.x1_m - r.x_m;
    const T e2 = y.x2_m_per_s - r.v_m_per_s;
    const T e3 = y.x3_m_per_s2 - r.a_m_per_s2;
    const T u0 = r.j_m_per_s3 - 3.0 * w * e3 - 3.0 * w * w * e2 - w * w * w * e1;
    return p.theta1 * (u0 - s.zf) + p.theta2 * y.x2_m_per_s + p.theta3 * y.x3_m_per_s2;
  }
};

/// AdrcLaw for a nominal model, gains and period, checked at construction.
class AdrcController final : public LawController<AdrcLaw> {
 public:
  AdrcController(const Theta& nominal, const AdrcGains& gains, double period_s);
  const char* name() const noexcept override { return "adrc"; }
  std::span<const char* const> internal_names() const noexcept override;
  double internal(std::size_t i) const noexcept override;

  /// ẑ3 and ẑf as the next step starts from.
  double x3_hat() const noexcept { return state().z3; }
  double f_hat() const noexcept { return state().zf; }
};

}  // namespace hyservo
