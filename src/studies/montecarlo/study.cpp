#include "hyservo/studies/montecarlo.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <map>
#include <optional>
#include <set>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "hyservo/core/interrupt.hpp"
#include "hyservo/core/random.hpp"
#include "hyservo/io/output.hpp"
#include "hyservo/studies/batch.hpp"
#include "run.hpp"

namespace hyservo {
namespace {

using nlohmann::json;

// Sample k's words: the Philox stream (seed, sample_draw) at counter k.
CounterStream sample_engine(std::uint64_t seed, std::uint64_t index) {
  return CounterStream(seed, RandomStream::sample_draw, index);
}

double uniform(CounterStream& rng, const Interval& i) {
  if (i.low == i.high) return i.low;
  return i.low + (i.high - i.low) * rng.uniform();
}

Disturbance disturbance_of(const Disturbance& base, const SampleDraw& d) {
  std::vector<DisturbanceComponent> out;
  for (const DisturbanceComponent& c : base.components()) {
    if (const auto* w = std::get_if<WindowSineDisturbance>(&c)) {
      WindowSineDisturbance x = *w;
      x.amplitude_N *= d.amplitude_scale;
      x.angular_frequency_rad_per_s *= d.frequency_scale;
      x.start_s = w->start_s + d.start_shift_s;
      x.end_s = x.start_s + (w->end_s - w->start_s) / d.frequency_scale;  // same periods
      out.emplace_back(x);
    } else if (const auto* f = std::get_if<SampledForceDisturbance>(&c)) {
      SampledForceDisturbance x = *f;  // the log scaled and shifted; its time scale kept
      x.scale *= d.amplitude_scale;
      x.start_s += d.start_shift_s;
      out.emplace_back(x);
    } else {
      ConstantDisturbance x = std::get<ConstantDisturbance>(c);
      x.value_N *= d.amplitude_scale;
      x.start_s += d.start_shift_s;
      out.emplace_back(x);
    }
  }
  return Disturbance(std::move(out));
}

}  // namespace

json shard_json(const Shard& s) {
  return json{{"index", s.index}, {"count", s.count}};
}

namespace {

std::pair<std::uint64_t, std::uint64_t> shard_range(const Shard& s, long samples) {
  const auto n = static_cast<std::uint64_t>(samples);
  const auto i = static_cast<std::uint64_t>(s.index), c = static_cast<std::uint64_t>(s.count);
  return {(i - 1) * n / c, i * n / c};
}

// The scenario's [uncertainty]; throws ScenarioError when it has none.
const UncertaintySet& uncertainty_of(const Scenario& s) {
  if (!s.uncertainty) {
    throw ScenarioError(s.source +
                        ": [uncertainty] is missing: the scenario defines no set to "
                        "draw samples from (docs/robustness.md)");
  }
  return *s.uncertainty;
}

}  // namespace

SampleDraw draw_sample(const Scenario& s, std::uint64_t seed, std::uint64_t index) {
  const UncertaintySet& u = uncertainty_of(s);
  CounterStream rng = sample_engine(seed, index);
  SampleDraw d;
  d.index = index;
  d.truth = s.true_parameters;
  for (const ParameterSpread& sp : u.plant) {
    double PlantParameters::*member = plant_parameter(sp.key);
    const double x = uniform(rng, Interval{sp.low, sp.high});
    d.truth.*member = sp.relative ? s.true_parameters.*member * x : x;
  }
  d.theta = theta_from(d.truth);
  if (u.disturbance.amplitude_scale)
    d.amplitude_scale = uniform(rng, *u.disturbance.amplitude_scale);
  if (u.disturbance.frequency_scale)
    d.frequency_scale = uniform(rng, *u.disturbance.frequency_scale);
  if (u.disturbance.start_shift_s) d.start_shift_s = uniform(rng, *u.disturbance.start_shift_s);
  d.noise_seed = rng.next();
  return d;
}

Scenario apply_draw(const Scenario& s, const SampleDraw& d) {
  Scenario out = s;
  out.true_parameters = d.truth;
  if (s.uncertainty && !s.uncertainty->disturbance.empty()) {
    out.disturbance = disturbance_of(s.disturbance, d);
  }
  out.simulation.sensors.seed = d.noise_seed;
  out.name = s.name + "-sample-" + std::to_string(d.index);
  return out;
}

Shard parse_shard(const std::string& text) {
  long i = 0, n = 0;
  char slash = 0, extra = 0;
  std::istringstream is(text);
  if (!(is >> i >> slash >> n) || slash != '/' || (is >> extra) || n < 1 || i < 1 || i > n) {
    throw std::invalid_argument("shard '" + text + "': expected I/N with 1 <= I <= N");
  }
  return Shard{i, n};
}

namespace {

// The study's header: what was run, from what, with which uncertainty and sensors.
json study_header(const Scenario& s, const MonteCarloSettings& settings,
                  const std::vector<std::string>& controllers) {
  const UncertaintySet& uncertainty = uncertainty_of(s);
  json header = json{{"scenario", s.name},
                     {"source", s.source},
                     {"digest", s.digest},
                     {"seed", settings.seed},
                     {"samples", settings.samples},
                     {"controllers", controllers},
                     {"u_sat_V", s.simulation.u_sat_V},
                     {"horizon_s", s.simulation.horizon_s},
                     {"period_s", s.simulation.period_s}};
  json spreads = json::array();
  for (const ParameterSpread& sp : uncertainty.plant) {
    spreads.push_back(json{{"key", sp.key},
                           {"low", sp.low},
                           {"high", sp.high},
                           {"relative", sp.relative},
                           {"scenario_value", s.true_parameters.*plant_parameter(sp.key)}});
  }
  header["uncertainty"]["plant"] = spreads;
  const DisturbanceFamily& fam = uncertainty.disturbance;
  auto interval = [](const std::optional<Interval>& i) {
    return i ? json::array({i->low, i->high}) : json(nullptr);
  };
  header["uncertainty"]["disturbance"] = {{"amplitude_scale", interval(fam.amplitude_scale)},
                                          {"frequency_scale", interval(fam.frequency_scale)},
                                          {"start_shift_s", interval(fam.start_shift_s)}};
  const SensorModel& sm = s.simulation.sensors;
  header["sensors"] = {{"position_resolution_m", sm.position_resolution_m},
                       {"position_noise_m", sm.position_noise_m},
                       {"velocity_noise_m_per_s", sm.velocity_noise_m_per_s},
                       {"acceleration_noise_m_per_s2", sm.acceleration_noise_m_per_s2},
                       {"velocity_resolution_m_per_s", sm.velocity_resolution_m_per_s},
                       {"acceleration_resolution_m_per_s2", sm.acceleration_resolution_m_per_s2}};
  header["nominal"] = plant_json(s.nominal_parameters);
  return header;
}

void check_settings(const MonteCarloSettings& settings) {
  if (settings.samples < 1) throw std::invalid_argument("montecarlo: samples must be >= 1");
  if (settings.samples_together < 1) {
    throw std::invalid_argument("montecarlo: samples_together must be >= 1");
  }
  if (settings.shard.count > settings.samples) {
    throw std::invalid_argument("montecarlo: " + std::to_string(settings.shard.count) +
                                " shards for " + std::to_string(settings.samples) +
                                " samples; expected at most one shard per sample");
  }
}

}  // namespace

void check_montecarlo_fits(const Scenario& s, const MonteCarloSettings& settings) {
  const auto [first, last] = shard_range(settings.shard, settings.samples);
  const std::size_t controllers =
      settings.controllers.empty() ? s.controllers.size() : settings.controllers.size();
  check_montecarlo_results_fit(static_cast<std::size_t>(last - first), controllers,
                               settings.results_budget_bytes);
}

MonteCarloRows run_montecarlo(const Scenario& s, const MonteCarloSettings& settings) {
  const UncertaintySet& uncertainty = uncertainty_of(s);
  check_settings(settings);
  const std::vector<std::string> controllers =
      settings.controllers.empty() ? s.controllers : settings.controllers;
  for (const std::string& c : controllers) (void)make_controller(s, c);  // rejects unknown ones

  MonteCarloRows rows;
  rows.shard = settings.shard;
  rows.header = study_header(s, settings, controllers);
  check_montecarlo_fits(s, settings);
  const auto [first, last] = shard_range(settings.shard, settings.samples);
  for (std::uint64_t k = first; k < last; ++k)
    rows.draws.push_back(draw_sample(s, settings.seed, k));

  const int threads = thread_count(settings.threads);
  const std::size_t total_runs = rows.draws.size() * controllers.size();
  rows.runs.resize(total_runs);
  std::atomic<std::size_t> done{0};
  auto report = [&](std::size_t samples) {
    const std::size_t d =
        done.fetch_add(samples * controllers.size()) + samples * controllers.size();
    if (settings.progress) settings.progress(d, total_runs);
  };
  if (detail::runs_together(s)) {
    // The samples advance in groups through simulate_together(): only the reference table is
    // shared (each group evaluates its samples' force and noise once a period for all their
    // controllers).
    std::optional<PrecomputedInputs> reference;
    if (precomputed_inputs_bytes({}, s.simulation, 1) <= settings.table_budget_bytes) {
      reference =
          precompute_inputs(s.trajectory, Disturbance{}, s.simulation, run_substeps(s), threads);
    }
    const std::size_t per_group = settings.samples_together;
    const std::size_t groups = (rows.draws.size() + per_group - 1) / per_group;
    parallel_for_each_index(groups, threads, [&](std::size_t g) {
      const std::size_t begin = g * per_group;
      const std::size_t end = std::min(begin + per_group, rows.draws.size());
      detail::run_group(s, controllers, rows, begin, end, reference ? &*reference : nullptr);
      report(end - begin);
    });
    return rows;
  }
  const bool disturbance_varies =
      !uncertainty.disturbance.empty() && !s.disturbance.components().empty();
  const detail::SampleTables tables = detail::sample_tables(
      s, rows.draws, disturbance_varies, controllers.size(), threads, settings.table_budget_bytes);
  parallel_for_each_index(rows.draws.size(), threads, [&](std::size_t i) {
    detail::run_sample_alone(s, controllers, rows, i, &tables);
    report(1);
  });
  return rows;
}

}  // namespace hyservo
