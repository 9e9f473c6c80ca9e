// simulate_together()'s engine (together.hpp): the runs of several samples of one affine
// three-state plant type advanced period by period, each phase done for every run before the
// next: the sample's force and noise, then every run's measurement, every controller (the runs of
// one controller slot stepped as lanes where its type offers them: Controller::lanes), then
// every run's limit, metrics and folded RK4 map (one loop). The runs are independent, so the
// processor overlaps their chains of dependent arithmetic (a single run waits on each period's
// chain: sensors → controller → plant). Each run does ClosedLoop::step's arithmetic through the
// same functions (measurement_of, apply_sensors, apply_noise_free_sensors, stage_time,
// SensorModel::noise, LinearRk4Propagator::advance, MetricsAccumulator) in the same order, hence
// simulate()'s result bit for bit; a run that faults stops here and is run again alone.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "hyservo/core/interrupt.hpp"
#include "hyservo/engine/closed_loop.hpp"
#include "hyservo/engine/detail/closed_loop_run.hpp"
#include "hyservo/engine/together.hpp"

namespace hyservo::detail {

// What a sample's runs share: its plant, folded map, force and noise of the current period, and
// where its runs are (runs[first_run, end_run): a sample's runs are consecutive).
template <PlantConcept P>
struct SampleLane {
  SampleLane(const P& p, const TogetherSample& spec, int n)
      : plant(&p),
        nominal(spec.nominal),
        disturbance(spec.disturbance),
        config(&spec.config),
        substeps(n),
        h(spec.config.period_s / n),
        propagator(p, h, n),
        support(spec.disturbance->support()),
        sensors(sensor_kind(spec.config.sensors)),
        noise_keys(spec.config.sensors.noise_keys()),
        forces(spec.disturbance->components().empty() ? 0 : static_cast<std::size_t>(2 * n + 1)) {}
  const P* plant;
  const PlantParameters* nominal;
  const Disturbance* disturbance;
  const SimulationConfig* config;
  int substeps;
  double h;
  LinearRk4Propagator propagator;
  std::pair<double, double> support;
  SensorKind sensors;          // noisy: the period's noise drawn once for all its runs
  PhiloxRoundKeys noise_keys;  // of its sensors' noise stream
  std::vector<double> forces;  // this period's force at its 2n + 1 stage times; empty: f ≡ 0
  bool forced = false;
  // forces.back() holds f(t_{k+1}), period k + 1's first stage (the same time, the same double)
  bool next_force_known = false;
  std::array<double, 3> noise{};
  std::size_t first_run = 0, end_run = 0;
};

// One run: its state, controller and metrics.
template <PlantConcept P>
struct RunLane {
  typename P::State x;
  double u_applied = 0.0;  // the limited input: this period's once the controller stepped
  Controller* controller;
  std::size_t sample;
  MetricsAccumulator metrics;
  std::size_t lane = 0;  // its place in its controller group's lanes
  double error = 0.0;    // this period's y − x1d
  bool active = true;
};

// The measurement of period k of every active run of sample s, into its place in `measured`
// (its group's lanes are consecutive there), the sensor model applied by `sensors(m)`, and the
// tracking error its metrics take.
// (Spans, not the vectors: a store into a run could alias a vector's own pointer, which would then
// be loaded again for every run.)
template <PlantConcept P, class Sensors>
[[gnu::always_inline]] inline void measure_sample(const SampleLane<P>& s,
                                                  std::span<RunLane<P>> runs,
                                                  const ReferenceSample& ref, Sensors&& sensors,
                                                  std::span<Measurement> measured) noexcept {
  const P& plant = *s.plant;
  const double f = s.forced ? s.forces[0] : 0.0;
  const bool true_acceleration = s.config->acceleration == AccelerationMeasurement::true_state;
  for (std::size_t i = s.first_run; i < s.end_run; ++i) {
    RunLane<P>& r = runs[i];
    if (!r.active) continue;
    const PlantOutputs out = plant.outputs(r.x);
    const double x3 = true_acceleration ? plant.acceleration(r.x, f)
                                        : load_acceleration(*s.nominal, out.state, 0.0);
    Measurement& m = measured[r.lane];
    m = measurement_of(out, x3, r.u_applied);
    sensors(m);
    r.error = out.state.y_m - ref.x_m;
  }
}

// measure_sample() for sensors that quantise without noise: out of line, so that the loops of
// exact and noisy sensors (a study's) keep their registers.
template <PlantConcept P>
[[gnu::noinline]] void measure_quantising_sample(const SampleLane<P>& s, std::span<RunLane<P>> runs,
                                                 const ReferenceSample& ref, long k,
                                                 const ZigguratTable& ziggurat,
                                                 std::span<Measurement> measured) noexcept {
  const SensorModel& sensors = s.config->sensors;
  auto noise = [&] { return sensors.noise(ziggurat, s.noise_keys, k); };
  measure_sample(
      s, runs, ref, [&](Measurement& m) noexcept { apply_noise_free_sensors(sensors, noise, m); },
      measured);
}

// The measurement of period k of every active run, into its place in `measured` (its group's
// lanes are consecutive there), and the tracking error its metrics take. A sample whose sensors
// only quantise is measured by measure_quantising_sample().
template <PlantConcept P>
void measure_lanes(const std::vector<SampleLane<P>>& samples, std::span<RunLane<P>> runs,
                   const ReferenceSample& ref, long k, const ZigguratTable& ziggurat,
                   std::span<Measurement> measured) noexcept {
  for (const SampleLane<P>& s : samples) {
    if (s.sensors == SensorKind::quantising) {
      measure_quantising_sample(s, runs, ref, k, ziggurat, measured);
      continue;
    }
    const bool noisy = s.sensors == SensorKind::noisy;
    measure_sample(
        s, runs, ref,
        [&](Measurement& m) noexcept {
          if (noisy) apply_sensors(s.config->sensors, s.noise, m);
        },
        measured);
  }
}

// The controllers of one slot of every sample (lanes [first, first + controllers.size()) of
// `measured`; lane first + j is run run_of[j]), stepped together when their type offers it
// (Controller::lanes).
struct ControllerGroup {
  std::size_t first = 0;
  std::vector<Controller*> controllers;
  std::vector<std::size_t> run_of;
  std::unique_ptr<ControllerLanes> lanes;
};

// Every group's commands for period k into u_cmd (by lane). A group stepped together steps the
// controllers of stopped runs too (their last measurement again): their commands are not used,
// and a stopped run is run again alone from a reset controller. One stepped by step() skips them.
template <PlantConcept P>
void step_groups(std::vector<ControllerGroup>& groups, const std::vector<RunLane<P>>& runs,
                 const std::vector<Measurement>& measured, const ReferenceSample& ref,
                 std::vector<double>& u_cmd) noexcept {
  for (ControllerGroup& g : groups) {
    const std::size_t n = g.controllers.size();
    if (g.lanes) {
      g.lanes->step(std::span<const Measurement>(measured).subspan(g.first, n), ref,
                    std::span<double>(u_cmd).subspan(g.first, n));
      continue;
    }
    for (std::size_t j = 0; j < n; ++j) {
      const std::size_t lane = g.first + j;
      if (runs[g.run_of[j]].active) u_cmd[lane] = g.controllers[j]->step(measured[lane], ref);
    }
  }
}

// The groups of every controller slot: slot c of every sample that has one, consecutive lanes.
template <PlantConcept P>
std::vector<ControllerGroup> controller_groups(const std::vector<SampleLane<P>>& samples,
                                               std::vector<RunLane<P>>& runs) {
  std::vector<ControllerGroup> groups;
  std::size_t lane = 0;
  for (std::size_t slot = 0;; ++slot) {
    ControllerGroup g;
    g.first = lane;
    for (const SampleLane<P>& s : samples) {
      if (s.first_run + slot >= s.end_run) continue;
      RunLane<P>& r = runs[s.first_run + slot];
      r.lane = lane++;
      g.controllers.push_back(r.controller);
      g.run_of.push_back(s.first_run + slot);
    }
    if (g.controllers.empty()) return groups;
    g.lanes = g.controllers.front()->lanes(g.controllers);
    groups.push_back(std::move(g));
  }
}

// Period k's limit and metrics (ClosedLoop::step up to the integration) and, when `advance`,
// the integration to t_{k+1}, for every active run, one run after the other. A run whose command
// is not finite, or whose new state is not finite or out of the envelope, stops and is listed in
// `rerun`. The stage forces of period k must be in place (forces_of_stages) when advancing.
template <PlantConcept P>
[[gnu::noinline]] void limit_and_advance(const std::vector<SampleLane<P>>& samples,
                                         std::span<RunLane<P>> runs, std::span<const double> u_cmd,
                                         double t, bool advance, RerunList& rerun) noexcept {
  for (const SampleLane<P>& s : samples) {
    const double u_sat = s.config->u_sat_V;
    const std::span<const double> f =
        s.forced ? std::span<const double>(s.forces) : std::span<const double>();
    for (std::size_t i = s.first_run; i < s.end_run; ++i) {
      RunLane<P>& r = runs[i];
      if (!r.active) continue;
      const double u = u_cmd[r.lane];
      if (!std::isfinite(u)) {
        r.active = false;
        rerun.push_back(i);
        continue;
      }
      r.u_applied = std::clamp(u, -u_sat, u_sat);
      r.metrics.add(t, r.error, u, r.u_applied);
      if (!advance) continue;
      const typename P::State x = s.propagator.advance(r.x, r.u_applied, f);
      bool ok = all_finite(x);
      if constexpr (requires { s.plant->within_envelope(x); }) {
        ok = ok && s.plant->within_envelope(x);
      }
      if (!ok) {
        r.active = false;
        rerun.push_back(i);
        continue;
      }
      // Element by element: a whole-array copy goes through the stack as two 8-byte stores read
      // back by one 16-byte load, which the processor cannot forward (a stall of every period).
      for (std::size_t j = 0; j < x.size(); ++j) r.x[j] = x[j];
    }
  }
}

// The force of period k at its first stage, t_k (reused from the previous period's last stage
// when that was evaluated), and whether the period meets the force's support.
template <PlantConcept P>
void force_at_start(SampleLane<P>& s, double t, double period_s) noexcept {
  s.forced = !s.forces.empty() && period_meets_support(t, period_s, s.support);
  if (s.forced) s.forces[0] = s.next_force_known ? s.forces.back() : s.disturbance->force_N(t);
  s.next_force_known = false;
}

// The force at the other stage times of period k (those of the RK4 substeps).
template <PlantConcept P>
void forces_of_stages(SampleLane<P>& s, long k, double period_s) noexcept {
  if (!s.forced) return;
  const std::size_t last = s.forces.size() - 1;
  for (std::size_t j = 1; j <= last; ++j)
    s.forces[j] = s.disturbance->force_N(stage_time(k, j, last, period_s, s.h));
  s.next_force_known = true;
}

// The runs of `samples`, made in run_lanes(), from t = 0 to the horizon (or until every run has
// stopped), their metrics into `results`.
template <PlantConcept P>
void run_lane_periods(std::span<const TogetherSample> specs, const Trajectory& trajectory,
                      std::span<const ReferenceSample> reference,
                      std::vector<SampleLane<P>>& samples, std::span<SimulationResult> results,
                      RerunList& rerun) {
  std::vector<RunLane<P>> runs;
  for (std::size_t s = 0; s < specs.size(); ++s) {
    const SimulationConfig& c = specs[s].config;
    samples[s].first_run = runs.size();
    samples[s].end_run = runs.size() + specs[s].controllers.size();
    for (Controller* ctrl : specs[s].controllers) {
      ctrl->reset();
      runs.push_back(RunLane<P>{
          samples[s].plant->state_from(c.initial), 0.0, ctrl, s,
          MetricsAccumulator(c.horizon_s, c.u_sat_V, c.windows, specs[s].disturbance->window())});
    }
  }
  std::vector<ControllerGroup> groups = controller_groups(samples, runs);
  std::vector<Measurement> measured(runs.size());
  std::vector<double> u_cmd(runs.size());
  const double T = specs[0].config.period_s;
  const long periods = std::lround(specs[0].config.horizon_s / T);
  const ZigguratTable& ziggurat = ziggurat_table();
  std::size_t active = runs.size();
  for (long k = 0; k <= periods && active > 0; ++k) {
    const double t = static_cast<double>(k) * T;
    if (k % kStopCheckPeriods == 0 && stop_requested()) {
      for (std::size_t i = 0; i < runs.size(); ++i) {
        if (!runs[i].active) continue;
        runs[i].active = false;
        results[i].completed = false;
        results[i].failure = "t = " + format_value(t) + " s: " + kInterruptedFailure;
      }
      break;
    }
    const ReferenceSample ref =
        reference.empty() ? evaluate(trajectory, t) : reference[static_cast<std::size_t>(k)];
    for (SampleLane<P>& s : samples) {
      force_at_start(s, t, T);
      if (s.sensors == SensorKind::noisy) {
        s.noise = s.config->sensors.noise(ziggurat, s.noise_keys, k);
      }
    }
    const std::size_t faults = rerun.size();
    measure_lanes(samples, std::span<RunLane<P>>(runs), ref, k, ziggurat,
                  std::span<Measurement>(measured));
    step_groups(groups, runs, measured, ref, u_cmd);
    const bool advance = k < periods;
    if (advance) {
      for (SampleLane<P>& s : samples) forces_of_stages(s, k, T);
    }
    limit_and_advance(samples, std::span<RunLane<P>>(runs), std::span<const double>(u_cmd), t,
                      advance, rerun);
    active -= rerun.size() - faults;
  }
  for (std::size_t i = 0; i < runs.size(); ++i) {
    SimulationResult& out = results[i];
    out.controller = runs[i].controller->name();
    out.plant_model = P::kModelName;
    out.substeps = samples[runs[i].sample].substeps;
    out.metrics = runs[i].metrics.finish();
  }
}

// simulate_together() for samples whose plants are all P; false if one is not.
template <PlantConcept P>
bool run_lanes(std::span<const TogetherSample> specs, const Trajectory& trajectory,
               std::span<const ReferenceSample> reference, std::span<SimulationResult> results,
               RerunList& rerun) {
  std::vector<SampleLane<P>> samples;
  samples.reserve(specs.size());
  for (const TogetherSample& spec : specs) {
    const P* p = spec.plant->template as<P>();
    if (p == nullptr) return false;
    samples.emplace_back(*p, spec, spec.plant->substeps(spec.config));
  }
  run_lane_periods<P>(specs, trajectory, reference, samples, results, rerun);
  return true;
}

}  // namespace hyservo::detail
