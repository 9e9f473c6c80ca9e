#include "run.hpp"

#include <algorithm>
#include <memory>
#include <set>
#include <stdexcept>

#include "hyservo/core/interrupt.hpp"

namespace hyservo::detail {

// Whether the scenario's plant model advances samples together (the linear model).
bool runs_together(const Scenario& s) {
  try {
    return make_plant(s).runs_together();
  } catch (const std::exception&) {
    return false;  // every sample then fails alone, with the reason
  }
}

SampleTables sample_tables(const Scenario& s, const std::vector<SampleDraw>& draws,
                           bool disturbance_varies, std::size_t controllers, int threads,
                           std::size_t budget) {
  SampleTables t;
  t.disturbance_varies = disturbance_varies;
  std::set<int> substep_counts;
  for (const SampleDraw& d : draws) {
    const int n = run_substeps(s, d.truth);
    if (n <= kMaxSubsteps) substep_counts.insert(n);
  }
  // The tables only within the budget (otherwise every run evaluates its inputs in the loop,
  // bitwise the same): the reference, and a force table per substep count or per thread.
  std::size_t force_bytes = 0;
  for (const int n : substep_counts) {
    force_bytes = std::max(force_bytes, precomputed_inputs_bytes(s.disturbance, s.simulation, n) -
                                            precomputed_inputs_bytes({}, s.simulation, n));
  }
  // A sample's controllers share its sensor noise, drawn once into a table per thread (beside a
  // copy of the shared force table when the disturbance does not vary).
  t.share_noise = controllers > 1 && !s.simulation.sensors.noise_free();
  const double per_thread = t.disturbance_varies || t.share_noise ? threads : 0.0;
  const double table_bytes =
      static_cast<double>(precomputed_inputs_bytes({}, s.simulation, 1)) +
      static_cast<double>(force_bytes) *
          (per_thread + (t.disturbance_varies ? 0.0 : static_cast<double>(substep_counts.size()))) +
      (t.share_noise ? static_cast<double>(sensor_noise_bytes(s.simulation)) * threads : 0.0);
  t.within_budget = table_bytes <= static_cast<double>(budget);
  if (!t.within_budget) return t;
  t.reference =
      precompute_inputs(s.trajectory, Disturbance{}, s.simulation, run_substeps(s), threads);
  if (!t.disturbance_varies) {
    for (const int n : substep_counts) {  // those within kMaxSubsteps: a stiffer sample fails alone
      t.shared_force.emplace(n, precompute_force(*t.reference, s.disturbance, n, threads));
    }
  }
  return t;
}

namespace {

// The row of sample i under controller c, named.
SampleRun& run_row(const std::vector<std::string>& controllers, MonteCarloRows& rows, std::size_t i,
                   std::size_t c) {
  SampleRun& out = rows.runs[i * controllers.size() + c];
  out.sample = rows.draws[i].index;
  out.controller = controllers[c];
  return out;
}

// What a run gave, into its row.
void set_result(SampleRun& out, const SimulationResult& r) {
  out.metrics = r.metrics;
  out.completed = r.completed;
  out.failure = r.failure;
}

// Sample i's runs marked failed with `why`.
void fail_sample(const std::vector<std::string>& controllers, MonteCarloRows& rows, std::size_t i,
                 const std::string& why) {
  for (std::size_t c = 0; c < controllers.size(); ++c) {
    SampleRun& out = run_row(controllers, rows, i, c);
    out.completed = false;
    out.failure = why;
  }
}

// Why a drawn plant too stiff for the period cannot run (check_substeps' message).
std::string too_stiff(const Scenario& sample) {
  try {
    check_substeps(make_plant(sample), sample.simulation);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return {};
}

}  // namespace

// Sample i under every controller, one run after another (with the tables, if any).
void run_sample_alone(const Scenario& s, const std::vector<std::string>& controllers,
                      MonteCarloRows& rows, std::size_t i, const SampleTables* tables) {
  const Scenario sample = apply_draw(s, rows.draws[i]);
  const int n = run_substeps(sample);
  if (n > kMaxSubsteps) return fail_sample(controllers, rows, i, too_stiff(sample));
  const bool use = tables != nullptr && tables->within_budget;
  std::optional<PrecomputedInputs> own;
  if (use && tables->disturbance_varies) {
    own = precompute_force(*tables->reference, sample.disturbance, n);
  }
  if (use && tables->share_noise) {
    // The sample's own force table moved in, or a copy of the shared one.
    own = own ? with_sensor_noise(std::move(*own), sample.simulation.sensors)
              : with_sensor_noise(tables->shared_force.at(n), sample.simulation.sensors);
  }
  const PrecomputedInputs* inputs = !use ? nullptr : own ? &*own : &tables->shared_force.at(n);
  SimulationConfig cfg = sample.simulation;
  cfg.record = false;
  for (std::size_t c = 0; c < controllers.size(); ++c) {
    SampleRun& out = run_row(controllers, rows, i, c);
    if (stop_requested()) {
      out.completed = false;
      out.failure = kInterruptedFailure;
      continue;
    }
    try {
      const PlantModel plant = make_plant(sample);
      const std::unique_ptr<Controller> ctrl = make_controller(sample, controllers[c]);
      set_result(out, simulate(plant, sample.nominal_parameters, *ctrl, sample.trajectory,
                               sample.disturbance, cfg, inputs));
    } catch (const std::exception& e) {  // a drawn plant that is not physical
      out.completed = false;
      out.failure = e.what();
    }
  }
}

// Samples [begin, end) under every controller, advanced together (simulate_together: each run
// bitwise what it gives alone). A sample whose plant or controllers cannot be built, or a group
// that simulate_together() refuses, runs alone, where each run fails with its own reason.
void run_group(const Scenario& s, const std::vector<std::string>& controllers, MonteCarloRows& rows,
               std::size_t begin, std::size_t end, const PrecomputedInputs* reference) {
  const std::size_t count = end - begin;
  std::vector<Scenario> samples;
  std::vector<PlantModel> plants;
  std::vector<std::unique_ptr<Controller>> owned;
  std::vector<Controller*> ctrl;
  std::vector<std::size_t> members;
  samples.reserve(count);
  plants.reserve(count);
  ctrl.reserve(count * controllers.size());
  for (std::size_t i = begin; i < end; ++i) {
    if (stop_requested()) {
      fail_sample(controllers, rows, i, kInterruptedFailure);
      continue;
    }
    Scenario sample = apply_draw(s, rows.draws[i]);
    if (run_substeps(sample) > kMaxSubsteps) {
      fail_sample(controllers, rows, i, too_stiff(sample));
      continue;
    }
    std::vector<std::unique_ptr<Controller>> made;
    try {
      PlantModel plant = make_plant(sample);
      for (const std::string& c : controllers) made.push_back(make_controller(sample, c));
      plants.push_back(std::move(plant));
    } catch (const std::exception&) {
      run_sample_alone(s, controllers, rows, i, nullptr);
      continue;
    }
    for (std::unique_ptr<Controller>& c : made) {
      ctrl.push_back(c.get());
      owned.push_back(std::move(c));
    }
    sample.simulation.record = false;
    samples.push_back(std::move(sample));
    members.push_back(i);
  }
  std::vector<TogetherSample> group;
  for (std::size_t m = 0; m < members.size(); ++m) {
    group.push_back(TogetherSample{
        &plants[m], &samples[m].nominal_parameters, &samples[m].disturbance, samples[m].simulation,
        std::span<Controller* const>(ctrl).subspan(m * controllers.size(), controllers.size())});
  }
  std::vector<SimulationResult> results;
  try {
    results = simulate_together(group, s.trajectory, reference);
  } catch (const std::exception&) {
    for (const std::size_t i : members) run_sample_alone(s, controllers, rows, i, nullptr);
    return;
  }
  for (std::size_t m = 0; m < members.size(); ++m) {
    for (std::size_t c = 0; c < controllers.size(); ++c) {
      set_result(run_row(controllers, rows, members[m], c), results[m * controllers.size() + c]);
    }
  }
}

}  // namespace hyservo::detail
