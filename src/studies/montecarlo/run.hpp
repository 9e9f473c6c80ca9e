// How run_montecarlo runs its samples (montecarlo.cpp): in groups through simulate_together()
// for a plant model that runs in lanes, otherwise one sample at a time with shared input tables.
#pragma once

#include <cstddef>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "hyservo/studies/montecarlo.hpp"

namespace hyservo::detail {

// The input tables of a study run sample by sample: the reference; force tables by substep count
// when the disturbance does not vary (otherwise each sample builds its own force table), and a
// sample's sensor noise shared by its controllers.
struct SampleTables {
  bool within_budget = false;
  bool disturbance_varies = false;
  bool share_noise = false;
  std::optional<PrecomputedInputs> reference;
  std::map<int, PrecomputedInputs> shared_force;
};

/// A draw as partial results and the re-derivation of draws compare it (partial.cpp).
nlohmann::json draw_json(const SampleDraw& d);

/// Whether the scenario's plant model advances samples together (the linear model).
bool runs_together(const Scenario& s);
/// The tables for these draws within `budget` bytes (none beyond it).
SampleTables sample_tables(const Scenario& s, const std::vector<SampleDraw>& draws,
                           bool disturbance_varies, std::size_t controllers, int threads,
                           std::size_t budget);
/// Sample i under every controller, one run after another (with the tables, if any), into rows.
void run_sample_alone(const Scenario& s, const std::vector<std::string>& controllers,
                      MonteCarloRows& rows, std::size_t i, const SampleTables* tables);
/// Samples [begin, end) under every controller, advanced together, into rows.
void run_group(const Scenario& s, const std::vector<std::string>& controllers, MonteCarloRows& rows,
               std::size_t begin, std::size_t end, const PrecomputedInputs* reference);

}  // namespace hyservo::detail
