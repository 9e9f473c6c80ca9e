// One closed loop of a plant model and a controller, period by period: sample, measure (with
// the sensor model), control, limit, integrate. A group of one run through the period loop
// (detail/period_loop.hpp) that simulate() and every study run.
#pragma once

#include <span>

#include "hyservo/control/controller.hpp"
#include "hyservo/core/disturbance.hpp"
#include "hyservo/core/trajectory.hpp"
#include "hyservo/engine/detail/period_loop.hpp"
#include "hyservo/engine/run_inputs.hpp"
#include "hyservo/engine/simulation_config.hpp"
#include "hyservo/model/plant.hpp"

namespace hyservo {

/// One closed loop, configured once; `step()` advances one controller period. `step()` is
/// real-time safe: noexcept, no allocation, no I/O (tested with a malloc-counting guard). The
/// objects passed in must outlive the loop.
template <PlantConcept Plant>
class ClosedLoop {
 public:
  /// `pre`, if given, must have been built for this trajectory, disturbance and settings
  /// (checked by simulate()); otherwise the trajectory and force are evaluated as needed.
  ClosedLoop(const Plant& plant, const PlantParameters& nominal, Controller& controller,
             const Trajectory& trajectory, const Disturbance& disturbance,
             const SimulationConfig& config, const PrecomputedInputs* pre = nullptr)
      : trajectory_(trajectory), config_(config), pre_(pre) {
    Controller* const one[] = {&controller};
    detail::add_sample(group_, plant, nominal, disturbance, config_,
                       resolve_substeps(config_, plant.fastest_mode_rad_per_s()), one, pre);
    detail::finish_group(group_, false);
    reset();
  }
  ClosedLoop(const ClosedLoop&) = delete;
  ClosedLoop& operator=(const ClosedLoop&) = delete;

  void reset() noexcept {
    detail::Run<Plant>& r = group_.runs.front();
    detail::Sample<Plant>& s = group_.samples.front();
    r.controller->reset();
    r.x = s.plant->state_from(config_.initial);
    r.u_applied = 0.0;
    s.reset();
    k_ = 0;
  }
  long periods() const noexcept { return group_.periods; }
  long index() const noexcept { return k_; }
  int substeps() const noexcept { return group_.samples.front().substeps; }
  /// y, ẏ, P_L of the current state.
  PlantState state() const noexcept {
    return group_.samples.front().plant->outputs(group_.runs.front().x).state;
  }

  /// Samples at t_k, steps the controller, applies the limited command and, unless this is the
  /// last sample (k = periods), integrates the plant to t_{k+1}. A fault leaves the state at t_k.
  PeriodRecord step() noexcept {
    const double t = static_cast<double>(k_) * config_.period_s;
    const auto table = pre_ ? pre_->reference : std::span<const ReferenceSample>();
    group_.runs.front().active = true;
    group_.active = 1;
    Keep keep;
    detail::step_period(group_, k_, detail::reference_at(trajectory_, table, k_, t), keep);
    if (keep.record.fault == Fault::none) ++k_;
    return keep.record;
  }

 private:
  struct Keep {  // the period loop's sink: the one run's record
    PeriodRecord record;
    bool period(std::size_t, long, double t, const ReferenceSample& ref,
                const detail::Sample<Plant>& s, const detail::Run<Plant>& r,
                double u_cmd) noexcept {
      record = detail::record_of(t, ref, s, r, u_cmd);
      return true;
    }
    void stop(std::size_t, long, const PeriodRecord& r) noexcept { record = r; }
    void interrupted(std::size_t, double) noexcept {}
  };

  const Trajectory& trajectory_;
  SimulationConfig config_;
  const PrecomputedInputs* pre_;
  detail::Group<Plant, true> group_;
  long k_ = 0;
};

}  // namespace hyservo
