// libFuzzer target: a scenario that parses is run — every controller on its true plant, a
// Monte Carlo sample if it has an [uncertainty] table, a batch of two variants — for a bounded
// number of periods (a budget of RK4 substeps per input, so a slow input is a finding only if it
// is slow per substep). Once the scenario is accepted nothing may throw, abort, hang or exhaust
// memory: a run either completes or fails with its reason. libFuzzer's -timeout and
// -rss_limit_mb make a hang or a bad_alloc a finding (test.sh runs it for a minute).
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "hyservo/engine/simulator.hpp"
#include "hyservo/scenario/scenario.hpp"
#include "hyservo/studies/batch.hpp"
#include "hyservo/studies/montecarlo.hpp"

namespace {

constexpr double kSubstepBudget = 2e5;  // RK4 substeps per input, all runs together

// The scenario with its horizon cut to what the budget allows for `runs` runs (at least one
// period). The metric windows are re-validated against the shorter horizon; a scenario whose
// windows do not fit it is run as it is but only if it is within the budget already.
bool shorten(hyservo::Scenario& s, std::size_t runs) {
  const int n = hyservo::run_substeps(s);
  const double periods =
      std::max(1.0, std::floor(kSubstepBudget / (n * static_cast<double>(runs))));
  if (s.simulation.horizon_s / s.simulation.period_s <= periods) return true;
  hyservo::SimulationConfig c = s.simulation;
  c.horizon_s = periods * c.period_s;
  try {
    c.validate();
  } catch (const std::invalid_argument&) {
    return false;  // a window beyond the shortened horizon: too long to run here
  }
  s.simulation = c;
  return true;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  hyservo::Scenario s;
  try {
    s = hyservo::parse_scenario(text, "fuzz.toml");
  } catch (const hyservo::ScenarioError&) {
    return 0;  // rejected with a message: the other target's business
  }
  if (s.controllers.empty() || !shorten(s, s.controllers.size() * 2 + 2)) return 0;
  // Every controller on the true plant (exceptions escape: a finding).
  const hyservo::PlantModel plant = hyservo::make_plant(s);
  hyservo::SimulationConfig cfg = s.simulation;
  cfg.record = false;
  for (const auto& name : s.controllers) {
    const auto c = hyservo::make_controller(s, name);
    (void)hyservo::simulate(plant, s.nominal_parameters, *c, s.trajectory, s.disturbance, cfg);
  }
  // A batch of the scenario and itself with another mass: the shared tables and the pool.
  std::vector<hyservo::Scenario> variants{s, s};
  variants[1].true_parameters.mass_kg *= 1.5;
  (void)hyservo::run_batch(variants, {s.controllers.front()}, 1);
  // One Monte Carlo sample (a drawn plant too stiff fails alone, with its reason).
  if (s.uncertainty) {
    hyservo::MonteCarloSettings m;
    m.samples = 1;
    m.threads = 1;
    m.controllers = {s.controllers.front()};
    (void)hyservo::run_montecarlo(s, m);
  }
  return 0;
}
