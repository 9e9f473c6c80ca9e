// The nominal run the benchmarks compare with: consistent Case 1 over 20 s (100 001 periods), the
// plant, a controller and the input tables built once (4 RK4 substeps), no time series unless
// asked. BM_Case1Run_* (bench_main.cpp) time it; BM_MonteCarloStudyRunRatio
// (bench_montecarlo.cpp) times a study run against it.
#pragma once

#include <memory>
#include <string>

#include "hyservo/hyservo.hpp"

namespace hyservo::bench {

class NominalRun {
 public:
  explicit NominalRun(const char* controller, bool record = false)
      : scenario_(
            load_scenario(std::string(HYSERVO_SOURCE_DIR) + "/scenarios/consistent-case1.toml")),
        plant_(make_plant(scenario_)),
        controller_(make_controller(scenario_, controller)),
        config_(with_record(scenario_.simulation, record)),
        pre_(precompute_inputs(scenario_.trajectory, scenario_.disturbance, config_, 4)) {}

  /// One whole run, the input tables used or (precomputed = false) evaluated in the run.
  SimulationResult run(bool precomputed = true) const {
    return simulate(plant_, scenario_.nominal_parameters, *controller_, scenario_.trajectory,
                    scenario_.disturbance, config_, precomputed ? &pre_ : nullptr);
  }
  const SimulationConfig& config() const noexcept { return config_; }

 private:
  static SimulationConfig with_record(SimulationConfig c, bool record) {
    c.record = record;
    return c;
  }
  Scenario scenario_;
  PlantModel plant_;
  std::unique_ptr<Controller> controller_;
  SimulationConfig config_;
  PrecomputedInputs pre_;
};

}  // namespace hyservo::bench
