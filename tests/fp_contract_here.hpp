// The closed loop and the lanes compiled in a translation unit of their own for a processor with
// fused multiply-add (fp_contract_here.cpp, a library built with -march=x86-64-v3 and hidden
// symbols), for test_together.cpp: without -ffp-contract=off their a · b + c would be fused.
#pragma once

#include <span>
#include <vector>

#include "hyservo/engine/simulator.hpp"
#include "hyservo/engine/together.hpp"

namespace hyservo::test {
#define HYSERVO_FMA_TEST_API __attribute__((visibility("default")))

/// simulate() of a linear plant through this translation unit's own closed loop.
HYSERVO_FMA_TEST_API SimulationResult closed_loop_here(
    const LinearValvePlant& plant, const PlantParameters& nominal, Controller& controller,
    const Trajectory& trajectory, const Disturbance& disturbance, const SimulationConfig& config);
/// simulate_together() of linear-plant samples through this translation unit's own lanes.
HYSERVO_FMA_TEST_API std::vector<SimulationResult> lanes_here(
    std::span<const TogetherSample> samples, const Trajectory& trajectory);
}  // namespace hyservo::test
