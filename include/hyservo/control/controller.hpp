// Tracking controllers for the design model (7), θ1n ẋ3 = u − θ2n x2 − θ3n x3 + Δ(t).
//
// The controllers themselves are in srise.hpp, rise.hpp, pid.hpp (and plugins); each registers
// itself with the registry (registry.hpp).
//
// All controllers share one interface: configure once (constructor), `reset()`, then
// `step(measurement, reference)` once per controller period. `step` is real-time safe: noexcept,
// no allocation, no I/O, deterministic (the same inputs after `reset()` give the same outputs,
// bit for bit).
#pragma once

#include <limits>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "hyservo/core/parameters.hpp"
#include "hyservo/core/trajectory.hpp"

namespace hyservo {

/// What the controller measures, as a rig's sensors give it: x1 = y, x2 = ẏ, x3 = ÿ (the
/// simulator chooses how x3 is obtained: the true acceleration, or from the pressure with nominal
/// parameters; [sensors] adds noise and quantisation to these three), the load pressure P_L, the
/// chamber pressures where the plant model has them, and the input the valve actually received
/// in the previous period, after the actuator limit (what anti-windup needs; 0 at the first).
struct Measurement {
  double x1_m = 0.0;
  double x2_m_per_s = 0.0;
  double x3_m_per_s2 = 0.0;
  double pL_Pa = 0.0;                                       ///< P_L = P_1 − P_2
  double p1_Pa = std::numeric_limits<double>::quiet_NaN();  ///< P_1; NaN where not modelled
  double p2_Pa = std::numeric_limits<double>::quiet_NaN();  ///< P_2; NaN where not modelled
  double u_applied_V = 0.0;  ///< u of the previous period after the limit |u| ≤ u_sat
};

/// Model compensation of (12) and (24), with the misprint of the misprints in
/// docs/paper-reproduction.md corrected: u_a = θ1n x⃛1d + θ2n ẋ1d + θ3n ẍ1d  [V], over the number
/// type of a law (law.hpp: double, or two runs' θn at once).
template <class T>
inline T feedforward(T theta1, T theta2, T theta3, const ReferenceSample& r) noexcept {
  return theta1 * r.j_m_per_s3 + theta2 * r.v_m_per_s + theta3 * r.a_m_per_s2;
}
/// feedforward() of a nominal θ.
inline double feedforward_V(const Theta& n, const ReferenceSample& r) noexcept {
  return feedforward(n.theta1, n.theta2, n.theta3, r);
}

class Controller;

/// A controller's linearisation about an operating point, as a discrete-time state space in
/// deviations from it: with the measured inputs m = (x1, x2, x3, P_L, u_applied) and the law's
/// states s,
///   c_k = C s_k + D m_k,   s_{k+1} = A s_k + B m_k.
/// Matrices row-major (A: n×n, B: n×5, C: 1×n, D: 1×5). `left_out` names the terms the
/// linearisation leaves out (a sign term, which has no derivative at zero), empty if none.
struct LinearisedController {
  static constexpr std::size_t kInputs = 5;
  static constexpr const char* kInputNames[kInputs] = {"x1_m", "x2_m_per_s", "x3_m_per_s2", "pL_Pa",
                                                       "u_applied_V"};
  std::size_t states = 0;
  std::vector<double> A, B, C, D;
  std::string left_out;
};

/// Several controllers of one type stepped in one call: what a Monte Carlo study does with the
/// same controller on several samples at once (simulate_together). `step` must give, for each
/// lane i, exactly what controller i's own step(y[i], r) gives (bit for bit) and advance that
/// controller's state as step() does; the lanes' controllers are the objects given to
/// Controller::lanes(), which stay valid and are not stepped otherwise meanwhile.
class ControllerLanes {
 public:
  virtual ~ControllerLanes() = default;
  virtual void step(std::span<const Measurement> y, const ReferenceSample& r,
                    std::span<double> u_cmd) noexcept = 0;
};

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
  /// The controllers of `group` (this one's type, each reset) stepped together, or nullptr
  /// (the default): each is then stepped through step(). A controller written as a law over its
  /// number type (LawController, law.hpp) gives lanes of two runs at a time; another class C can
  /// override this with `return lanes_of<C>(group);` (C::step inlined, no virtual call per lane).
  virtual std::unique_ptr<ControllerLanes> lanes(std::span<Controller* const> group) const {
    (void)group;
    return nullptr;
  }
  /// The law linearised about the operating point where it measures `at` and tracks the constant
  /// `reference` (its state there: two steps from reset at that point), or nothing when the
  /// controller does not offer it (the default). Every LawController offers it (law.hpp).
  virtual std::optional<LinearisedController> linearised(const Measurement& at,
                                                         const ReferenceSample& reference) const {
    (void)at;
    (void)reference;
    return std::nullopt;
  }
};

/// ControllerLanes over controllers of the final class C: C::step called directly (inlined where
/// it is defined) for each lane in turn, so each lane's arithmetic is its step()'s. For a
/// controller whose step() is not written as a law over its number type (law.hpp), which gives
/// two lanes at a time.
template <class C>
class LanesOf final : public ControllerLanes {
 public:
  explicit LanesOf(std::vector<C*> lanes) : lanes_(std::move(lanes)) {}
  void step(std::span<const Measurement> y, const ReferenceSample& r,
            std::span<double> u_cmd) noexcept override {
    const ReferenceSample reference = r;  // a copy the lanes' stores cannot alias
    for (std::size_t i = 0; i < lanes_.size(); ++i) {
      u_cmd[i] = lanes_[i]->C::step(y[i], reference);
    }
  }

 private:
  std::vector<C*> lanes_;
};

/// The controllers of `group` as C, or none when one of them is not a C (C final: a class derived
/// from C could override step(), which a lanes class calling C::step would then skip).
template <class C>
std::vector<C*> controllers_of(std::span<Controller* const> group) {
  static_assert(std::is_final_v<C>, "controllers_of<C>: C must be a final class");
  std::vector<C*> lanes;
  lanes.reserve(group.size());
  for (Controller* c : group) {
    auto* typed = dynamic_cast<C*>(c);
    if (typed == nullptr) return {};
    lanes.push_back(typed);
  }
  return lanes;
}

/// LanesOf<C> of `group`, or nullptr when a controller of it is not a C.
template <class C>
std::unique_ptr<ControllerLanes> lanes_of(std::span<Controller* const> group) {
  std::vector<C*> lanes = controllers_of<C>(group);
  if (lanes.empty()) return nullptr;
  return std::make_unique<LanesOf<C>>(std::move(lanes));
}

}  // namespace hyservo
