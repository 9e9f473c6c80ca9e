#include <cmath>
#include <stdexcept>
#include <utility>
#include <vector>

#include "hyservo/engine/simulator.hpp"

namespace hyservo {
namespace {

// Whether the samples can advance together: one model that runs in lanes, no series recorded,
// one period and horizon (one period loop).
bool lanes_apply(std::span<const TogetherSample> samples) {
  const SimulationConfig& first = samples.front().config;
  for (const TogetherSample& s : samples) {
    if (s.config.record || s.config.period_s != first.period_s ||
        s.config.horizon_s != first.horizon_s || !s.plant->runs_together()) {
      return false;
    }
  }
  return true;
}

SimulationResult run_alone(const TogetherSample& s, Controller& c, const Trajectory& trajectory) {
  return simulate(*s.plant, *s.nominal, c, trajectory, *s.disturbance, s.config);
}

}  // namespace

std::vector<SimulationResult> simulate_together(std::span<const TogetherSample> samples,
                                                const Trajectory& trajectory,
                                                const PrecomputedInputs* reference) {
  std::vector<std::pair<const TogetherSample*, Controller*>> runs;  // in the results' order
  for (const TogetherSample& s : samples) {
    if (!s.plant || !s.nominal || !s.disturbance) {
      throw std::invalid_argument("simulate_together: a sample without a plant, nominal or force");
    }
    // What simulate() checks first, so that the same input throws the same error.
    s.config.validate();
    s.nominal->validate();
    check_substeps(*s.plant, s.config);
    if (reference && (reference->period_s != s.config.period_s ||
                      reference->periods != std::lround(s.config.horizon_s / s.config.period_s))) {
      throw std::invalid_argument(
          "simulate_together: the reference table was built for another period or horizon");
    }
    for (Controller* c : s.controllers) {
      if (c == nullptr) throw std::invalid_argument("simulate_together: a controller is null");
      detail::check_recorder_capacity(*c);
      runs.emplace_back(&s, c);
    }
  }
  std::vector<SimulationResult> results(runs.size());
  if (samples.empty()) return results;
  const std::span<const ReferenceSample> ref =
      reference ? reference->reference : std::span<const ReferenceSample>();
  if (lanes_apply(samples) &&
      samples.front().plant->runner().run_together(samples, trajectory, ref, results)) {
    return results;
  }
  for (std::size_t i = 0; i < runs.size(); ++i) {
    results[i] = run_alone(*runs[i].first, *runs[i].second, trajectory);
  }
  return results;
}

}  // namespace hyservo
