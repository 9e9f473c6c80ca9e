// What the period loop (period_loop.hpp) advances: a group of samples (a true plant with its
// force, sensors and integration) and runs (a state and a controller on a sample), the runs of
// one controller slot side by side so that their controllers can step as lanes.
#pragma once

#include <cmath>
#include <cstddef>
#include <memory>
#include <optional>
#include <span>
#include <utility>
#include <vector>

#include "hyservo/control/controller.hpp"
#include "hyservo/core/disturbance.hpp"
#include "hyservo/core/random.hpp"
#include "hyservo/engine/detail/sensing.hpp"
#include "hyservo/engine/run_inputs.hpp"
#include "hyservo/engine/simulation_config.hpp"
#include "hyservo/model/plant.hpp"
#include "hyservo/model/rk4.hpp"

namespace hyservo::detail {

// A sample: the true plant, what its controllers believe, its force and settings, and where its
// runs are in the group (runs[first_run, end_run)).
template <PlantConcept P>
struct Sample {
  static constexpr bool kFolded = is_affine_plant<P>() && P::kStates == 3;

  // `pre`, if given, was built for this trajectory, disturbance and settings: its force (and its
  // noise, where drawn for these sensors) is read instead of evaluated.
  Sample(const P& p, const PlantParameters& believed, const Disturbance& d,
         const SimulationConfig& c, int n, const PrecomputedInputs* tables)
      : plant(&p),
        nominal(&believed),
        disturbance(&d),
        config(&c),
        pre(tables != nullptr && !tables->force_N.empty() ? tables : nullptr),
        noise_table(tables != nullptr && !tables->sensor_noise.empty() &&
                            tables->noise_sensors.same_noise(c.sensors)
                        ? tables->sensor_noise.data()
                        : nullptr),
        substeps(n),
        h(c.period_s / n),
        support(d.support()),
        sensors(sensor_kind(c.sensors)),
        noise_keys(c.sensors.noise_keys()),
        own_forces(d.components().empty() || pre != nullptr ? 0
                                                            : static_cast<std::size_t>(2 * n + 1)),
        forced_ever(!d.components().empty()) {
    if constexpr (kFolded) propagator.emplace(p, h, n);
  }
  const P* plant;
  const PlantParameters* nominal;
  const Disturbance* disturbance;
  const SimulationConfig* config;
  const PrecomputedInputs* pre;  // its force table, if any
  const double* noise_table;     // its noise table, if any (three a period)
  int substeps;
  double h;
  std::optional<LinearRk4Propagator> propagator;  // kFolded
  std::pair<double, double> support;
  SensorKind sensors;
  PhiloxRoundKeys noise_keys;
  std::vector<double> own_forces;  // the stage forces when evaluated here (2n + 1)
  bool forced_ever;                // f is not identically zero
  // This period: the force at t_k + j h/2, j = 0 … 2n (empty: f = 0 at all of them), and the
  // noise (noisy sensors).
  std::span<const double> forces;
  std::array<double, 3> noise{};
  std::array<double, 3> noise_ahead{};  // of period ahead_period (a group of one's)
  long ahead_period = -1;
  bool next_force_known = false;  // own_forces.back() is f(t_k) of the coming period
  std::size_t first_run = 0, end_run = 0;

  void reset() noexcept {
    ahead_period = -1;
    next_force_known = false;
  }
  // Period k's noise, out of line: the generator's code kept out of the period's hot path.
  [[gnu::noinline]] std::array<double, 3> draw_noise(long k) const noexcept {
    return config->sensors.noise(ziggurat_table(), noise_keys, k);
  }
};

// A run: its state, controller and the measurement of the current period.
template <PlantConcept P>
struct Run {
  typename P::State x;
  Controller* controller;
  std::size_t sample;
  std::size_t lane = 0;    // its place in `measured` and `u_cmd` (its slot's lanes consecutive)
  double u_applied = 0.0;  // the limited input of the previous period, then of this one
  PlantState state{};      // y, ẏ, P_L at t_k
  double x3 = 0.0;         // the acceleration as measured at t_k
  bool active = true;
};

// The controllers of one slot of every sample (lanes [first, first + controllers.size()); lane
// first + j is run run_of[j]), stepped together when their type offers it (Controller::lanes).
struct ControllerGroup {
  std::size_t first = 0;
  std::vector<Controller*> controllers;
  std::vector<std::size_t> run_of;
  std::unique_ptr<ControllerLanes> lanes;
};

// The samples and runs of a group. `One`: a group of one sample with one run (simulate()'s,
// ClosedLoop's), whose loops the compiler then drops: the same code, with the counts known.
template <PlantConcept P, bool One = false>
struct Group {
  using Plant = P;
  static constexpr bool kOne = One;
  static constexpr std::size_t kExtent = One ? 1 : std::dynamic_extent;
  std::vector<Sample<P>> samples;
  std::vector<Run<P>> runs;
  std::vector<ControllerGroup> slots;
  std::vector<Measurement> measured;
  std::vector<double> u_cmd;
  double period_s = 0.0;
  long periods = 0;
  std::size_t active = 0;

  std::span<Sample<P>, kExtent> sample_list() noexcept {
    return std::span<Sample<P>, kExtent>(samples.data(), One ? 1 : samples.size());
  }
  std::span<ControllerGroup, kExtent> slot_list() noexcept {
    return std::span<ControllerGroup, kExtent>(slots.data(), One ? 1 : slots.size());
  }
  std::size_t first_run(const Sample<P>& s) const noexcept { return One ? 0 : s.first_run; }
  std::size_t end_run(const Sample<P>& s) const noexcept { return One ? 1 : s.end_run; }
  std::size_t lane(const Run<P>& r) const noexcept { return One ? 0 : r.lane; }
  // A group of one's run is active at every period it is stepped in.
  bool active_run(const Run<P>& r) const noexcept { return One || r.active; }
};

// Adds a sample and a run on it for each controller (reset); then finish_group().
template <PlantConcept P, bool One>
void add_sample(Group<P, One>& g, const P& plant, const PlantParameters& nominal,
                const Disturbance& d, const SimulationConfig& c, int substeps,
                std::span<Controller* const> controllers, const PrecomputedInputs* pre = nullptr) {
  Sample<P>& s = g.samples.emplace_back(plant, nominal, d, c, substeps, pre);
  s.first_run = g.runs.size();
  for (Controller* ctrl : controllers) {
    ctrl->reset();
    g.runs.push_back(Run<P>{plant.state_from(c.initial), ctrl, g.samples.size() - 1});
  }
  s.end_run = g.runs.size();
}

// The slots (slot c: controller c of every sample that has one), the lanes of each where
// `lanes`, the buffers, the horizon (the first sample's: a group shares period and horizon).
template <PlantConcept P, bool One>
void finish_group(Group<P, One>& g, bool lanes) {
  std::size_t lane = 0;
  for (std::size_t slot = 0;; ++slot) {
    ControllerGroup c;
    c.first = lane;
    for (const Sample<P>& s : g.samples) {
      if (s.first_run + slot >= s.end_run) continue;
      Run<P>& r = g.runs[s.first_run + slot];
      r.lane = lane++;
      c.controllers.push_back(r.controller);
      c.run_of.push_back(s.first_run + slot);
    }
    if (c.controllers.empty()) break;
    if (lanes) c.lanes = c.controllers.front()->lanes(c.controllers);
    g.slots.push_back(std::move(c));
  }
  g.measured.resize(g.runs.size());
  g.u_cmd.resize(g.runs.size());
  const SimulationConfig& c = *g.samples.front().config;
  g.period_s = c.period_s;
  g.periods = std::lround(c.horizon_s / c.period_s);
  g.active = g.runs.size();
}

}  // namespace hyservo::detail
