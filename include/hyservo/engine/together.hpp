// Several closed-loop runs advanced together: what a Monte Carlo study does with its samples.
#pragma once

#include <cstddef>
#include <span>
#include <vector>

#include "hyservo/control/controller.hpp"
#include "hyservo/core/disturbance.hpp"
#include "hyservo/core/parameters.hpp"
#include "hyservo/core/trajectory.hpp"
#include "hyservo/engine/run_inputs.hpp"
#include "hyservo/engine/simulation_config.hpp"
#include "hyservo/model/plant.hpp"

namespace hyservo {

class PlantModel;

/// One sample for simulate_together(): a true plant, what its controllers believe, its force and
/// settings, and the controllers to run on it (each run resets its controller first). The
/// objects pointed to must outlive the call.
struct TogetherSample {
  const PlantModel* plant = nullptr;
  const PlantParameters* nominal = nullptr;
  const Disturbance* disturbance = nullptr;
  SimulationConfig config;
  std::span<Controller* const> controllers;
};

/// Every sample under each of its controllers: the results in that order (sample by sample, its
/// controllers in order), each bitwise what simulate(*plant, *nominal, *controller, trajectory,
/// *disturbance, config) gives (tests/test_together.cpp), and an exception where simulate()
/// would throw (the first one met). Samples of one affine three-state plant model (the linear
/// one), with the same period and horizon and `config.record` false, advance together period by
/// period: every run is sampled and controlled, then every run integrated, so that the processor
/// overlaps the runs' independent chains of dependent arithmetic; a sample's force and sensor
/// noise are then evaluated once for all its controllers (the period loop of every run:
/// engine/detail/period_loop.hpp). Other samples run one by one through simulate().
/// `reference`, if given, supplies the reference samples (precompute_inputs() for this
/// trajectory, period and horizon, else std::invalid_argument; its force and noise are not used).
std::vector<SimulationResult> simulate_together(std::span<const TogetherSample> samples,
                                                const Trajectory& trajectory,
                                                const PrecomputedInputs* reference = nullptr);

namespace detail {
/// The plant models whose samples simulate_together() advances as one group: affine, three
/// states (one folded map). The period loop runs a group of any model; only these are measured
/// to gain from it (the others run one by one with shared input tables).
template <class P>
inline constexpr bool kRunsTogether = is_affine_plant<P>() && P::kStates == 3;
}  // namespace detail

}  // namespace hyservo
