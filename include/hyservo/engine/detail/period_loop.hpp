// The period loop: every closed-loop run goes through it, simulate()'s run and ClosedLoop::step as
// a group of one, a Monte Carlo study's samples as a group of many. A group holds samples (a true
// plant with its force, sensors and integration) and runs (a state and a controller on a sample).
// A period is done phase by phase for the whole group:
//   1. each sample's force at its stage times and its sensor noise (drawn once for its runs);
//   2. each run's measurement at t_k, through its sensor model;
//   3. each controller slot's controllers (lanes of one type stepped together where it offers
//      them: Controller::lanes);
//   4. each run's limit |u| ≤ u_sat, its PeriodRecord handed to the sink, and its integration to
//      t_{k+1} (a period's RK4 substeps folded into one affine map for an affine three-state
//      plant: LinearRk4Propagator), checked finite and inside the pressure envelope.
// The runs are independent, so in a group the processor overlaps their chains of dependent
// arithmetic; a run's own arithmetic does not depend on the group it is in (the results of a
// group are each run's alone, bit for bit: tests/test_together.cpp). A run that faults stops;
// the sink gets the faulting period's record.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <span>

#include "hyservo/control/controller.hpp"
#include "hyservo/core/interrupt.hpp"
#include "hyservo/core/trajectory.hpp"
#include "hyservo/engine/detail/group.hpp"
#include "hyservo/engine/detail/sensing.hpp"
#include "hyservo/engine/run_inputs.hpp"
#include "hyservo/model/plant.hpp"
#include "hyservo/model/rk4.hpp"

namespace hyservo::detail {

// The record of a period that ended without a fault, `r` as the period left it (its state
// advanced, or at t_k on the last period).
template <PlantConcept P>
PeriodRecord record_of(double t, const ReferenceSample& ref, const Sample<P>& s, const Run<P>& r,
                       double u_cmd) noexcept {
  return PeriodRecord{t,           ref,         s.forces.empty() ? 0.0 : s.forces[0],
                      r.state,     r.x3,        u_cmd,
                      r.u_applied, Fault::none, s.plant->outputs(r.x).state};
}

// Phase 1 for one sample: the force at period k's stage times (only the first on the last
// period, which is not integrated) and the sensor noise.
template <bool One, PlantConcept P>
[[gnu::always_inline]] inline void begin_period(Sample<P>& s, long k, double t,
                                                bool advance) noexcept {
  const double T = s.config->period_s;
  s.forces = {};
  if (s.pre != nullptr) {
    const PrecomputedInputs& p = *s.pre;
    if (k >= p.first_forced_period && k <= p.last_forced_period) {
      const std::size_t per = 2 * static_cast<std::size_t>(s.substeps);
      const auto offset = static_cast<std::size_t>(k - p.first_forced_period) * per;
      s.forces = std::span<const double>(p.force_N).subspan(offset, per + 1);
    }
  } else if (s.forced_ever && period_meets_support(t, T, s.support)) {
    std::vector<double>& f = s.own_forces;
    const std::size_t last = f.size() - 1;
    f[0] = s.next_force_known ? f[last] : s.disturbance->force_N(t);
    s.next_force_known = advance;
    if (advance) {
      for (std::size_t j = 1; j <= last; ++j)
        f[j] = s.disturbance->force_N(stage_time(k, j, last, T, s.h));
    }
    s.forces = f;
  } else {
    s.next_force_known = false;
  }
  if (s.sensors != SensorKind::noisy) return;
  if (s.noise_table != nullptr) {
    const double* row = s.noise_table + 3 * static_cast<std::size_t>(k);
    s.noise = {row[0], row[1], row[2]};
    return;
  }
  if constexpr (One) {
    // A single run waits on each period's chain (sensors, controller, plant): its noise drawn one
    // period ahead, so that the generator's dependent multiplications run beside that chain
    // instead of in front of the measurement. A group's runs overlap each other instead.
    s.noise = s.ahead_period == k ? s.noise_ahead : s.draw_noise(k);
    s.noise_ahead = s.draw_noise(k + 1);
    s.ahead_period = k + 1;
  } else {
    s.noise = s.config->sensors.noise(ziggurat_table(), s.noise_keys, k);
  }
}

// Phase 2 for one sample's runs: the measurement into each run's lane, `sensors(m)` applied
// (through pointers, as in limit_and_advance()).
template <PlantConcept P, bool One, class Sensors>
[[gnu::always_inline]] inline void measure_sample(Group<P, One>& g, const Sample<P>& s,
                                                  Sensors&& sensors) noexcept {
  const P& plant = *s.plant;
  const double f = s.forces.empty() ? 0.0 : s.forces[0];
  const bool true_acceleration = s.config->acceleration == AccelerationMeasurement::true_state;
  Run<P>* const runs = g.runs.data();
  Measurement* const measured = g.measured.data();
  for (std::size_t i = g.first_run(s); i < g.end_run(s); ++i) {
    Run<P>& r = runs[i];
    if (!g.active_run(r)) continue;
    const PlantOutputs out = plant.outputs(r.x);
    const double x3 = true_acceleration ? plant.acceleration(r.x, f)
                                        : load_acceleration(*s.nominal, out.state, 0.0);
    Measurement& m = measured[g.lane(r)];
    m = measurement_of(out, x3, r.u_applied);
    sensors(m);
    // Field by field: a whole-struct copy reads the two 8-byte stores of out.state back as one
    // 16-byte load, which the processor cannot forward (a stall of every period).
    r.state.y_m = out.state.y_m;
    r.state.v_m_per_s = out.state.v_m_per_s;
    r.state.pL_Pa = out.state.pL_Pa;
    r.x3 = m.x3_m_per_s2;
  }
}

// measure_sample() for sensors that quantise without noise: out of line, so that the loops of
// exact and noisy sensors (a study's) keep their registers.
template <PlantConcept P, bool One>
[[gnu::noinline]] void measure_quantising_sample(Group<P, One>& g, const Sample<P>& s,
                                                 long k) noexcept {
  const SensorModel& sensors = s.config->sensors;
  auto noise = [&] { return s.draw_noise(k); };
  measure_sample(g, s,
                 [&](Measurement& m) noexcept { apply_noise_free_sensors(sensors, noise, m); });
}

// Phase 2 for the group.
template <PlantConcept P, bool One>
[[gnu::always_inline]] inline void measure_runs(Group<P, One>& g, long k) noexcept {
  for (const Sample<P>& s : g.sample_list()) {
    if (s.sensors == SensorKind::quantising) {
      measure_quantising_sample(g, s, k);
      continue;
    }
    const bool noisy = s.sensors == SensorKind::noisy;
    measure_sample(g, s, [&](Measurement& m) noexcept {
      if (noisy) apply_sensors(s.config->sensors, s.noise, m);
    });
  }
}

// Phase 3: every slot's commands into u_cmd (by lane). Lanes stepped together step the
// controllers of stopped runs too (their last measurement again; the commands are not used);
// controllers stepped one by one skip them.
template <PlantConcept P, bool One>
[[gnu::always_inline]] inline void step_controllers(Group<P, One>& g,
                                                    const ReferenceSample& ref) noexcept {
  for (ControllerGroup& c : g.slot_list()) {
    const std::size_t n = One ? 1 : c.controllers.size();
    if (!One && c.lanes) {
      c.lanes->step(std::span<const Measurement>(g.measured).subspan(c.first, n), ref,
                    std::span<double>(g.u_cmd).subspan(c.first, n));
      continue;
    }
    for (std::size_t j = 0; j < n; ++j) {
      const std::size_t lane = One ? 0 : c.first + j;
      if (g.active_run(g.runs[c.run_of[j]]))
        g.u_cmd[lane] = c.controllers[j]->step(g.measured[lane], ref);
    }
  }
}

// One period of the plant from x under u with the stage forces f (empty: f = 0).
template <PlantConcept P>
typename P::State integrate(const Sample<P>& s, const typename P::State& x, double u,
                            std::span<const double> f, double t) noexcept {
  if constexpr (Sample<P>::kFolded) {
    return s.propagator->advance(x, u, f);
  } else {
    typename P::State next = x;
    const bool forced = !f.empty();
    for (int i = 0; i < s.substeps; ++i) {
      const std::size_t j = 2 * static_cast<std::size_t>(i);
      next = rk4_step(*s.plant, next, u, forced ? f[j] : 0.0, forced ? f[j + 1] : 0.0,
                      forced ? f[j + 2] : 0.0, t + i * s.h, s.h);
    }
    return next;
  }
}

// x advanced one period from t under u with the stage forces f: Fault::none, or the fault that
// stops a run (a state not finite or outside the pressure envelope; x is then that state).
template <PlantConcept P>
[[gnu::always_inline]] inline Fault advance_state(const Sample<P>& s, typename P::State& x,
                                                  double u, std::span<const double> f,
                                                  double t) noexcept {
  x = integrate(s, x, u, f, t);
  if (!all_finite(x)) [[unlikely]]
    return Fault::state_not_finite;
  if constexpr (requires { s.plant->within_envelope(x); }) {
    if (!s.plant->within_envelope(x)) [[unlikely]]
      return Fault::pressure_envelope;
  }
  return Fault::none;
}

// The reference at period k (time t): from `reference` (periods + 1 samples) or evaluated.
inline ReferenceSample reference_at(const Trajectory& trajectory,
                                    std::span<const ReferenceSample> reference, long k,
                                    double t) noexcept {
  return reference.empty() ? evaluate(trajectory, t) : reference[static_cast<std::size_t>(k)];
}

// Phase 4: each active run's limit and, when `advance`, its integration to t_{k+1}; then the
// sink is told: sink.period(run, k, t, ref, sample, run, u_cmd) (record_of() gives its record;
// false stops the run, as the sink failed it), or, for a run whose command is not finite or whose
// new state is not finite or leaves the envelope, sink.stop(run, k, record) (the run stops; its
// state stays at t_k).
template <PlantConcept P, bool One, class Sink>
[[gnu::always_inline]] inline void limit_and_advance(Group<P, One>& g, long k, double t,
                                                     const ReferenceSample& ref, bool advance,
                                                     Sink& sink) {
  // Pointers, not the vectors: a store into a run could alias a vector's own pointer, which
  // would then be loaded again for every run.
  Run<P>* const runs = g.runs.data();
  const double* const commands = g.u_cmd.data();
  for (const Sample<P>& s : g.sample_list()) {
    const double u_sat = s.config->u_sat_V;
    const std::span<const double> forces = s.forces;
    const double f0 = forces.empty() ? 0.0 : forces[0];
    for (std::size_t i = g.first_run(s); i < g.end_run(s); ++i) {
      Run<P>& r = runs[i];
      if (!g.active_run(r)) continue;
      const double u_cmd = commands[g.lane(r)];
      auto stop = [&](double u, Fault fault, const PlantState& next) {
        r.active = false;
        --g.active;
        sink.stop(i, k, PeriodRecord{t, ref, f0, r.state, r.x3, u_cmd, u, fault, next});
      };
      if (!std::isfinite(u_cmd)) [[unlikely]] {
        stop(0.0, Fault::command_not_finite, PlantState{});
        continue;
      }
      const double u = std::clamp(u_cmd, -u_sat, u_sat);
      r.u_applied = u;
      if (advance) [[likely]] {  // the last period is not integrated: its state stays at t_k
        typename P::State x = r.x;
        const Fault fault = advance_state(s, x, u, forces, t);
        if (fault != Fault::none) [[unlikely]] {
          stop(u, fault, s.plant->outputs(x).state);
          continue;
        }
        r.x = x;
      }
      if (!sink.period(i, k, t, ref, s, r, u_cmd)) [[unlikely]] {  // the sink refused its row
        r.active = false;
        --g.active;
      }
    }
  }
}

// Period k of every active run of the group, at reference `ref`.
template <PlantConcept P, bool One, class Sink>
[[gnu::always_inline]] inline void step_period(Group<P, One>& g, long k, const ReferenceSample& ref,
                                               Sink& sink) {
  const double t = static_cast<double>(k) * g.period_s;
  const bool advance = k < g.periods;
  for (Sample<P>& s : g.sample_list()) begin_period<One>(s, k, t, advance);
  measure_runs(g, k);
  step_controllers(g, ref);
  limit_and_advance(g, k, t, ref, advance, sink);
}

// The group from t = 0 to the horizon, or until every run has stopped, the reference from
// `reference` (periods + 1 samples) or evaluated. Stopped by a stop request (interrupt.hpp): then
// sink.interrupted(run, t) for every run still active.
template <PlantConcept P, bool One, class Sink>
void run_periods(Group<P, One>& g, const Trajectory& trajectory,
                 std::span<const ReferenceSample> reference, Sink& sink) {
  for (long k = 0; k <= g.periods && g.active > 0; ++k) {
    const double t = static_cast<double>(k) * g.period_s;
    if (k % kStopCheckPeriods == 0 && stop_requested()) {
      for (std::size_t i = 0; i < g.runs.size(); ++i) {
        if (g.runs[i].active) sink.interrupted(i, t);
      }
      return;
    }
    step_period(g, k, reference_at(trajectory, reference, k, t), sink);
  }
}

}  // namespace hyservo::detail
