#include <hyservo/hyservo.hpp>
#include <iostream>

int main() {
  const hyservo::Scenario s = hyservo::default_scenario();
  auto c = hyservo::make_controller(s, "srise");
  hyservo::SimulationConfig cfg = s.simulation;
  cfg.horizon_s = 1.0;
  const auto r = hyservo::simulate(hyservo::make_plant(s), s.nominal_parameters, *c, s.trajectory,
                                   s.disturbance, cfg);
  std::cout << "hyservo " << hyservo::kVersion << ": max|z1| = " << r.metrics.max_abs_error_m
            << " m\n";
  return r.completed && r.metrics.max_abs_error_m < 1e-3 ? 0 : 1;
}
