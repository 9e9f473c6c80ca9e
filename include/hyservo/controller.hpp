// Tracking controllers for the design model (7), θ1n ẋ3 = u − θ2n x2 − θ3n x3 + Δ(t).
//
// All controllers share one interface: configure once (constructor), `reset()`, then
// `step(measurement, reference)` once per controller period. `step` is real-time safe: noexcept,
// no allocation, no I/O, deterministic (the same inputs after `reset()` give the same outputs,
// bit for bit).
#pragma once

#include <span>
#include <string>

#include "hyservo/parameters.hpp"
#include "hyservo/trajectory.hpp"

namespace hyservo {

/// What the controller measures: x1 = y, x2 = ẏ, x3 = ÿ (the simulator chooses how x3 is
/// obtained: the true acceleration, or from the pressure with nominal parameters).
struct Measurement {
  double x1_m = 0.0;
  double x2_m_per_s = 0.0;
  double x3_m_per_s2 = 0.0;
};

/// Model compensation of (12) and (24), with the misprint of paper-notes §1 corrected:
/// u_a = θ1n x⃛1d + θ2n ẋ1d + θ3n ẍ1d  [V].
double feedforward_V(const Theta& nominal, const ReferenceSample& r) noexcept;

class Controller {
 public:
  virtual ~Controller() = default;
  /// Short name used in files and tables ("srise", "rise").
  virtual const char* name() const noexcept = 0;
  /// Back to the initial internal state (all internals zero).
  virtual void reset() noexcept = 0;
  /// One controller period: the command u_cmd [V] for this sample (before any actuator limit).
  virtual double step(const Measurement& y, const ReferenceSample& r) noexcept = 0;
  /// Names (with units) of the internal signals recorded with each step, e.g. "tanh_zf".
  virtual std::span<const char* const> internal_names() const noexcept = 0;
  /// Value of internal signal i as used by the last step's output.
  virtual double internal(std::size_t i) const noexcept = 0;
};

/// Gains of SRISE, named as in (9) and (12). All must be > 0 (Theorem 1).
struct SriseGains {
  double k1 = 50.0;     ///< 1/s, z2 = ż1 + k1 z1
  double k2 = 100.0;    ///< 1/s, z3 = ż2 + k2 z2 + tanh z_f
  double k3 = 50.0;     ///< 1/s, r = ż3 + k3 z3
  double kr1 = 20.0;    ///< couples z3 into z_f and v
  double kr2 = 10.0;    ///< 1/s, decay of tanh z_f
  double beta = 0.05;   ///< β, the sign gain in v̇
  double gamma1 = 0.7;  ///< V, bound of the robust term: |u_s| ≤ γ1
  /// Throws std::invalid_argument naming the first gain that is not finite and > 0.
  void validate() const;
};

/// Saturated RISE, (9) and (12):
///   z1 = x1 − x1d,  z2 = ż1 + k1 z1,  z3 = ż2 + k2 z2 + tanh z_f
///   ż_f = cosh²(z_f) [−γ1 kr1 z3 − kr2 tanh z_f]
///   u = u_a + γ1 tanh v,  v̇ = cosh²(v) [−kr1 k3 z3 − β sign z3]
///
/// Implementation in tanh coordinates, q = tanh z_f and w = tanh v. Since d tanh(x)/dt =
/// ẋ / cosh²(x), the cosh² factors cancel exactly:
///   q̇ = −γ1 kr1 z3 − kr2 q,   ẇ = −kr1 k3 z3 − β sign z3,   u = u_a + γ1 w.
/// Nothing overflows, and z3 and u need only q and w. z2 and ż2 use the measured x2, x3:
/// ż1 = x2 − ẋ1d, z̈1 = x3 − ẍ1d.
///
/// Discretisation at the controller period T_s: explicit (forward) Euler. The output of sample
/// k uses q_k, w_k; then q_{k+1} = q_k + T_s q̇_k and w_{k+1} = w_k + T_s ẇ_k (outputs before
/// updates, as a discrete S-function computes mdlOutputs before mdlUpdate). First order in
/// T_s (tested by halving the period).
///
/// |w| → 1: in continuous time v escapes to ±∞ in finite time if ẇ keeps its sign, and w = tanh v
/// cannot pass ±1. The discrete update is therefore projected onto [−1, 1]: at w = ±1 the
/// integrator holds (v = ±∞) until ẇ points back inside, where it resumes at once. The same
/// projection applies to q. So |u − u_a| ≤ γ1 holds at every sample, which is the bound (13).
/// `saturated_internal_steps()` counts the periods at which either projection was active.
class SriseController final : public Controller {
 public:
  SriseController(const Theta& nominal, const SriseGains& gains, double period_s);
  const char* name() const noexcept override { return "srise"; }
  void reset() noexcept override;
  double step(const Measurement& y, const ReferenceSample& r) noexcept override;
  std::span<const char* const> internal_names() const noexcept override;
  double internal(std::size_t i) const noexcept override;

  const SriseGains& gains() const noexcept { return gains_; }
  double tanh_zf() const noexcept { return q_out_; }
  double tanh_v() const noexcept { return w_out_; }
  /// z3 of the last step.
  double z3() const noexcept { return z3_; }
  long saturated_internal_steps() const noexcept { return projected_steps_; }

 private:
  Theta nominal_;
  SriseGains gains_;
  double period_s_;
  double q_ = 0.0, w_ = 0.0;          // states for the next output
  double q_out_ = 0.0, w_out_ = 0.0;  // values used by the last output
  double z3_ = 0.0;
  long projected_steps_ = 0;
};

/// Gains of RISE (24), shared with SRISE where the names match.
struct RiseGains {
  double k1 = 50.0;    ///< 1/s
  double k2 = 100.0;   ///< 1/s
  double k3 = 50.0;    ///< 1/s
  double kr1 = 20.0;   ///< V/(m/s²), proportional gain on z3
  double beta = 0.05;  ///< V/s, sign gain
  void validate() const;
};

/// RISE of [21] as the paper's (24), in the corrected form of paper-notes §1:
///   z2 = ż1 + k1 z1,  z3 = ż2 + k2 z2,  r = ż3 + k3 z3
///   u = u_a + u_s,  u_s = −kr1 (z3(t) − z3(0)) − ∫0^t [kr1 k3 z3 + β sign z3] dτ
/// so that u_s(0) = 0. z3(0) is the z3 of the first step after reset().
/// Discretisation: the integral by the explicit (left-rectangle) rule, I_{k+1} = I_k +
/// T_s [kr1 k3 z3_k + β sign z3_k]; u_k uses I_k. There is no anti-windup: the paper's RISE
/// "does not consider the effect from input saturation".
class RiseController final : public Controller {
 public:
  RiseController(const Theta& nominal, const RiseGains& gains, double period_s);
  const char* name() const noexcept override { return "rise"; }
  void reset() noexcept override;
  double step(const Measurement& y, const ReferenceSample& r) noexcept override;
  std::span<const char* const> internal_names() const noexcept override;
  double internal(std::size_t i) const noexcept override;

  const RiseGains& gains() const noexcept { return gains_; }
  /// ∫0^t [kr1 k3 z3 + β sign z3] dτ as used by the last output [V].
  double integral_V() const noexcept { return integral_out_; }

 private:
  Theta nominal_;
  RiseGains gains_;
  double period_s_;
  double integral_ = 0.0, integral_out_ = 0.0;
  double z3_initial_ = 0.0;
  bool first_ = true;
};

/// Gains of the industrial baseline, a PID position controller with velocity feedforward and
/// back-calculation anti-windup.
struct PidGains {
  double kp = 0.0;               ///< V/m
  double ki = 0.0;               ///< V/(m·s)
  double kd = 0.0;               ///< V·s/m (on the measured velocity error: no differentiation)
  double tracking_time_s = 0.0;  ///< T_t of the back-calculation; > 0 when ki > 0
  double u_limit_V = 0.0;        ///< the actuator limit the anti-windup tracks (u_sat)
  /// Throws std::invalid_argument naming the first gain out of range (kp > 0; ki, kd >= 0).
  void validate() const;
};

/// PID with velocity feedforward and back-calculation anti-windup (Åström & Hägglund):
///   e = x1d − x1,  ė = ẋ1d − x2 (measured velocity),  u_ff = θ2n ẋ1d
///   u = u_ff + kp e + I + kd ė,   İ = ki e + (sat(u) − u)/T_t,  sat = clamp to ±u_limit
/// u_ff is the command that holds the velocity ẋ1d in steady state on the design model (5).
/// Discretisation: explicit Euler at T_s, the output of sample k using I_k. The command returned
/// is u (the actuator clips it); the integrator tracks the clipped value, so it does not wind up.
class PidController final : public Controller {
 public:
  PidController(const Theta& nominal, const PidGains& gains, double period_s);
  const char* name() const noexcept override { return "pid"; }
  void reset() noexcept override;
  double step(const Measurement& y, const ReferenceSample& r) noexcept override;
  std::span<const char* const> internal_names() const noexcept override;
  double internal(std::size_t i) const noexcept override;
  const PidGains& gains() const noexcept { return gains_; }

 private:
  Theta nominal_;
  PidGains gains_;
  double period_s_;
  double integral_ = 0.0, integral_out_ = 0.0;
};

}  // namespace hyservo
