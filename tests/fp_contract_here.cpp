#include "fp_contract_here.hpp"

namespace hyservo::test {

SimulationResult closed_loop_here(const LinearValvePlant& plant, const PlantParameters& nominal,
                                  Controller& controller, const Trajectory& trajectory,
                                  const Disturbance& disturbance, const SimulationConfig& config) {
  return detail::run_closed_loop(plant, nominal, controller, trajectory, disturbance, config,
                                 nullptr, nullptr);
}

std::vector<SimulationResult> lanes_here(std::span<const TogetherSample> samples,
                                         const Trajectory& trajectory) {
  std::size_t runs = 0;
  for (const TogetherSample& s : samples) runs += s.controllers.size();
  std::vector<SimulationResult> results(runs);
  detail::run_lanes<LinearValvePlant>(samples, trajectory, {}, results);
  return results;
}

}  // namespace hyservo::test
