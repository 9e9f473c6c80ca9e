// The plant alone, one controller period at a time with the input held: what the plant FMU and
// the C API's plant run. It integrates exactly as a closed loop does (RK4 with the scenario's
// substeps, an affine plant's period folded into one map, the scenario's force at the stage
// times t_k + j h/2), so that driven by a run's applied input u_V it reproduces the run's states
// bit for bit. An external force, held over the period, can be added to the scenario's (or be
// the only one).
#pragma once

#include <memory>

#include "hyservo/control/controller.hpp"

namespace hyservo {

class OpenLoopPlant {
 public:
  virtual ~OpenLoopPlant() = default;
  /// Back to the scenario's initial state at t = 0.
  virtual void reset() noexcept = 0;
  /// Integrates [t_k, t_{k+1}) with u_V held and `external_force_N` added to the force. Returns
  /// false, leaving the state at t_k, when the state would become non-finite or leave the
  /// model's envelope (failure() says which).
  virtual bool advance(double u_V, double external_force_N) noexcept = 0;
  /// The true state at t_k as a Measurement: y, ẏ, ÿ (with the force at t_k, the external one
  /// included), P_L, P_1, P_2 (NaN where not modelled); u_applied_V is the last advance's input.
  virtual Measurement measure(double external_force_N) const noexcept = 0;
  /// The force the scenario applies at t_k (0 without a scenario disturbance).
  virtual double scenario_force_N() const noexcept = 0;
  virtual long period_index() const noexcept = 0;
  virtual double period_s() const noexcept = 0;
  virtual int substeps() const noexcept = 0;
  /// Empty, or why the last advance was refused.
  virtual const char* failure() const noexcept = 0;
};

}  // namespace hyservo
