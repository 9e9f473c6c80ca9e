#include "hyservo/studies/batch.hpp"
#include "hyservo/core/interrupt.hpp"

#include "hyservo/io/output.hpp"

#include <cmath>
#include <cstdio>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <thread>

namespace hyservo {
namespace {

std::string toml_float(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  std::string s = buf;
  // Keep it a TOML float.
  if (s.find_first_of(".eEin") == std::string::npos) s += ".0";
  return s;
}

// Runs with the same trajectory, disturbance and timing share their precomputed inputs.
bool same_inputs(const Scenario& a, const Scenario& b) {
  return a.simulation.period_s == b.simulation.period_s &&
         a.simulation.horizon_s == b.simulation.horizon_s && run_substeps(a) == run_substeps(b) &&
         a.trajectory == b.trajectory && a.disturbance == b.disturbance;
}

}  // namespace

int thread_count(int requested) noexcept {
  if (requested > 0) return requested;
  const unsigned n = std::thread::hardware_concurrency();
  return n == 0 ? 1 : static_cast<int>(n);
}

GridAxis parse_grid_axis(const std::string& text) {
  const auto eq = text.find('=');
  if (eq == std::string::npos || eq == 0 || eq + 1 == text.size()) {
    throw std::invalid_argument("grid '" + text +
                                "': expected KEY=V1,V2,... or KEY=START:STOP:COUNT");
  }
  GridAxis axis;
  axis.key = text.substr(0, eq);
  const std::string rhs = text.substr(eq + 1);
  if (rhs.find(':') != std::string::npos && rhs.find('"') == std::string::npos) {
    double a = 0, b = 0;
    long n = 0;
    char c1 = 0, c2 = 0, extra = 0;
    std::istringstream is(rhs);
    if (!(is >> a >> c1 >> b >> c2 >> n) || c1 != ':' || c2 != ':' || (is >> extra) || n < 1 ||
        n > 1000000 || !std::isfinite(a) || !std::isfinite(b)) {
      throw std::invalid_argument("grid '" + text +
                                  "': expected START:STOP:COUNT with COUNT in [1, 1e6]");
    }
    for (long i = 0; i < n; ++i) {
      const double v =
          n == 1 ? a : a + (b - a) * static_cast<double>(i) / static_cast<double>(n - 1);
      axis.values.push_back(toml_float(v));
    }
  } else {
    std::stringstream ss(rhs);
    for (std::string v; std::getline(ss, v, ',');) {
      if (v.empty()) throw std::invalid_argument("grid '" + text + "': empty value");
      axis.values.push_back(v);
    }
  }
  return axis;
}

void check_grid(const std::vector<GridAxis>& axes) {
  std::size_t variants = 1;
  for (std::size_t i = 0; i < axes.size(); ++i) {
    for (std::size_t j = 0; j < i; ++j) {
      if (axes[j].key == axes[i].key) {
        throw std::invalid_argument("grid key '" + axes[i].key +
                                    "' is given twice: one axis per key");
      }
    }
    if (axes[i].values.empty()) {  // no combination at all: nothing to run is a mistake
      throw std::invalid_argument("grid key '" + axes[i].key + "' has no values: give one or more");
    }
    const std::size_t n = axes[i].values.size();
    if (variants > kMaxGridVariants / n) {
      throw std::invalid_argument("the grid has more than " + std::to_string(kMaxGridVariants) +
                                  " combinations; split it into several batches");
    }
    variants *= n;
  }
}

std::vector<std::vector<ScenarioOverride>> grid_variants(const std::vector<GridAxis>& axes) {
  std::vector<std::vector<ScenarioOverride>> out(1);
  for (const GridAxis& a : axes) {
    std::vector<std::vector<ScenarioOverride>> next;
    next.reserve(out.size() * a.values.size());
    for (const auto& base : out) {
      for (const std::string& v : a.values) {
        auto o = base;
        o.push_back({a.key, v});
        next.push_back(std::move(o));
      }
    }
    out = std::move(next);
  }
  return out;
}

namespace {

// The shared input tables of a batch, made as the scenarios ask for them, within a byte budget:
// one per set of runs with the same trajectory, disturbance and timing (same_inputs), and on
// top of it one with the sensor noise of every period added (with_sensor_noise) per set of
// sensors that draw the same noise, so that each noise is drawn once.
class BatchTables {
 public:
  BatchTables(const std::vector<Scenario>& scenarios, std::size_t budget_bytes, int threads)
      : scenarios_(scenarios), budget_(budget_bytes), threads_(thread_count(threads)) {}

  // The table scenario i's runs read, or null: beyond the budget they evaluate their inputs in
  // the loop.
  const PrecomputedInputs* of(std::size_t i) {
    const Scenario& s = scenarios_[i];
    const PrecomputedInputs* table = inputs_of(i);
    if (!table || s.simulation.sensors.noise_free()) return table;
    for (const NoiseTable& n : noise_tables_) {
      if (n.base == table && n.sensors.same_noise(s.simulation.sensors)) return n.table.get();
    }
    // The noise, and the force the table copies.
    const std::size_t bytes =
        sensor_noise_bytes(s.simulation) + table->force_N.size() * sizeof(double);
    if (!within_budget(bytes)) return table;
    noise_tables_.push_back(NoiseTable{table, s.simulation.sensors,
                                       std::make_unique<PrecomputedInputs>(with_sensor_noise(
                                           *table, s.simulation.sensors, threads_))});
    bytes_ += bytes;
    return noise_tables_.back().table.get();
  }

 private:
  struct NoiseTable {
    const PrecomputedInputs* base;
    SensorModel sensors;
    std::unique_ptr<PrecomputedInputs> table;
  };

  bool within_budget(std::size_t bytes) const {
    return bytes <= budget_ - std::min(bytes_, budget_);
  }
  // The reference and force table of scenario i (shared with an earlier scenario's if the same).
  const PrecomputedInputs* inputs_of(std::size_t i) {
    const Scenario& s = scenarios_[i];
    const PrecomputedInputs* table = nullptr;
    for (const auto& [owner, t] : tables_) {
      if (same_inputs(scenarios_[owner], s)) table = t.get();
    }
    if (table) return table;
    const std::size_t bytes =
        precomputed_inputs_bytes(s.disturbance, s.simulation, run_substeps(s));
    if (!within_budget(bytes)) return nullptr;
    tables_.emplace_back(
        i, std::make_unique<PrecomputedInputs>(precompute_inputs(
               s.trajectory, s.disturbance, s.simulation, run_substeps(s), threads_)));
    bytes_ += bytes;
    return tables_.back().second.get();
  }

  const std::vector<Scenario>& scenarios_;
  std::size_t budget_;
  int threads_;
  std::size_t bytes_ = 0;
  std::vector<std::pair<std::size_t, std::unique_ptr<PrecomputedInputs>>>
      tables_;  // (owner, table)
  std::vector<NoiseTable> noise_tables_;
};

// One run of a batch: a scenario, a controller and the table its inputs are read from.
struct BatchJob {
  std::size_t scenario;
  const std::string* controller;
  const PrecomputedInputs* inputs;
};

BatchRun run_job(const BatchJob& job, const Scenario& s, const PlantModel& plant) {
  if (stop_requested())
    return BatchRun{job.scenario, *job.controller, {}, false, kInterruptedFailure};
  SimulationConfig cfg = s.simulation;
  cfg.record = false;
  try {
    // Made by the thread that runs it: controllers of concurrent runs must not share cache
    // lines (their states change every period).
    const std::unique_ptr<Controller> controller = make_controller(s, *job.controller);
    const SimulationResult r = simulate(plant, s.nominal_parameters, *controller, s.trajectory,
                                        s.disturbance, cfg, job.inputs);
    return BatchRun{job.scenario, r.controller, r.metrics, r.completed, r.failure};
  } catch (const std::exception& e) {
    // The variant is recorded as failed with the reason; the others still run.
    return BatchRun{job.scenario,
                    *job.controller,
                    {},
                    false,
                    std::string("the run could not be made: ") + e.what()};
  }
}

}  // namespace

std::vector<BatchRun> run_batch(const std::vector<Scenario>& scenarios,
                                const std::vector<std::string>& controllers, int threads,
                                std::size_t table_budget_bytes, const ProgressFn& progress) {
  // What every run needs, prepared before any thread starts: controllers (one per run: they
  // hold state), plants, and the shared input tables.
  BatchTables tables(scenarios, table_budget_bytes, threads);
  std::vector<PlantModel> plants;
  plants.reserve(scenarios.size());
  std::vector<BatchJob> jobs;
  for (std::size_t i = 0; i < scenarios.size(); ++i) {
    const Scenario& s = scenarios[i];
    plants.push_back(make_plant(s));
    const PrecomputedInputs* table = tables.of(i);
    for (const std::string& c : controllers) {
      (void)make_controller(s, c);  // throws here, before any thread starts, if undefined
      jobs.push_back(BatchJob{i, &c, table});
    }
  }
  std::vector<BatchRun> results(jobs.size());
  std::atomic<std::size_t> done{0};
  parallel_for_each_index(jobs.size(), threads, [&](std::size_t j) {
    results[j] = run_job(jobs[j], scenarios[jobs[j].scenario], plants[jobs[j].scenario]);
    const std::size_t d = done.fetch_add(1) + 1;
    if (progress) progress(d, jobs.size());
  });
  return results;
}

void batch_rows(const std::vector<GridAxis>& axes,
                const std::vector<std::vector<ScenarioOverride>>& variants,
                const std::vector<BatchRun>& runs, RowSink& sink) {
  std::vector<std::string> names = {"variant"};
  for (const auto& a : axes) names.push_back(a.key);
  names.emplace_back("controller");
  names.emplace_back("completed");
  for (const MetricInfo& m : kMetrics) names.emplace_back(m.name);
  names.emplace_back("failure");
  sink.columns(names);
  for (const auto& r : runs) {
    sink.count(r.variant);
    for (const auto& ov : variants.at(r.variant)) sink.text(ov.value);
    sink.text(r.controller);
    sink.text(r.completed ? "true" : "false");
    for (const MetricInfo& m : kMetrics) sink.number(metric_value(r.metrics, m));
    // The failure text without the separators of the format.
    std::string why = r.failure;
    std::replace(why.begin(), why.end(), ',', ';');
    std::replace(why.begin(), why.end(), '\n', ' ');
    sink.text(why);
    sink.end_row();
  }
}

std::string batch_csv(const std::vector<GridAxis>& axes,
                      const std::vector<std::vector<ScenarioOverride>>& variants,
                      const std::vector<BatchRun>& runs) {
  CsvRows csv;
  batch_rows(axes, variants, runs, csv);
  return csv.text();
}

}  // namespace hyservo
