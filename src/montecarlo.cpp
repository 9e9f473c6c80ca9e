#include "hyservo/montecarlo.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <map>
#include <optional>
#include <random>
#include <set>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "hyservo/batch.hpp"
#include "hyservo/interrupt.hpp"
#include "hyservo/output.hpp"

namespace hyservo {
namespace {

using nlohmann::json;

std::mt19937_64 sample_engine(std::uint64_t seed, std::uint64_t index) {
  std::seed_seq seq{static_cast<std::uint32_t>(seed), static_cast<std::uint32_t>(seed >> 32),
                    static_cast<std::uint32_t>(index), static_cast<std::uint32_t>(index >> 32)};
  return std::mt19937_64(seq);
}

double uniform(std::mt19937_64& rng, const Interval& i) {
  if (i.low == i.high) return i.low;
  return std::uniform_real_distribution<double>(i.low, i.high)(rng);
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
    } else {
      ConstantDisturbance x = std::get<ConstantDisturbance>(c);
      x.value_N *= d.amplitude_scale;
      x.start_s += d.start_shift_s;
      out.emplace_back(x);
    }
  }
  return Disturbance(std::move(out));
}

// Every metric of a run that has a distribution (kMetrics' `distribution`).
const std::vector<std::string>& summary_metrics() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> v;
    for (const MetricInfo& m : kMetrics) {
      if (m.distribution) v.emplace_back(m.name);
    }
    return v;
  }();
  return names;
}

std::optional<double> metric_value(const Metrics& m, const std::string& name) {
  const MetricInfo* info = find_metric(name);
  return info ? hyservo::metric_value(m, *info) : std::nullopt;
}

// Linear interpolation between order statistics of sorted `v` (numpy's default).
double percentile(const std::vector<double>& v, double p) {
  const double pos = p * static_cast<double>(v.size() - 1);
  const std::size_t lo = static_cast<std::size_t>(std::floor(pos));
  const std::size_t hi = std::min(lo + 1, v.size() - 1);
  return v[lo] + (pos - static_cast<double>(lo)) * (v[hi] - v[lo]);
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
  std::mt19937_64 rng = sample_engine(seed, index);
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
  d.noise_seed = rng();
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

MonteCarloRows run_montecarlo(const Scenario& s, const MonteCarloSettings& settings) {
  const UncertaintySet& uncertainty = uncertainty_of(s);
  if (settings.samples < 1) throw std::invalid_argument("montecarlo: samples must be >= 1");
  if (settings.shard.count > settings.samples) {
    throw std::invalid_argument("montecarlo: " + std::to_string(settings.shard.count) +
                                " shards for " + std::to_string(settings.samples) +
                                " samples; expected at most one shard per sample");
  }
  const std::vector<std::string> controllers =
      settings.controllers.empty() ? s.controllers : settings.controllers;
  for (const std::string& c : controllers) (void)make_controller(s, c);  // rejects unknown ones

  MonteCarloRows rows;
  rows.shard = settings.shard;
  rows.header = json{{"scenario", s.name},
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
  rows.header["uncertainty"]["plant"] = spreads;
  const DisturbanceFamily& fam = uncertainty.disturbance;
  auto interval = [](const std::optional<Interval>& i) {
    return i ? json::array({i->low, i->high}) : json(nullptr);
  };
  rows.header["uncertainty"]["disturbance"] = {{"amplitude_scale", interval(fam.amplitude_scale)},
                                               {"frequency_scale", interval(fam.frequency_scale)},
                                               {"start_shift_s", interval(fam.start_shift_s)}};
  const SensorModel& sm = s.simulation.sensors;
  rows.header["sensors"] = {
      {"position_resolution_m", sm.position_resolution_m},
      {"position_noise_m", sm.position_noise_m},
      {"velocity_noise_m_per_s", sm.velocity_noise_m_per_s},
      {"acceleration_noise_m_per_s2", sm.acceleration_noise_m_per_s2},
      {"velocity_resolution_m_per_s", sm.velocity_resolution_m_per_s},
      {"acceleration_resolution_m_per_s2", sm.acceleration_resolution_m_per_s2}};
  rows.header["nominal"] = plant_json(s.nominal_parameters);

  const auto [first, last] = shard_range(settings.shard, settings.samples);
  for (std::uint64_t k = first; k < last; ++k)
    rows.draws.push_back(draw_sample(s, settings.seed, k));

  // Shared by every sample: the reference table; force tables by substep count when the
  // disturbance does not vary (otherwise each sample builds its own force table).
  const int threads = thread_count(settings.threads);
  const bool disturbance_varies = !fam.empty() && !s.disturbance.components().empty();
  std::set<int> substep_counts;
  for (const SampleDraw& d : rows.draws) {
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
  const double table_bytes =
      static_cast<double>(precomputed_inputs_bytes({}, s.simulation, 1)) +
      static_cast<double>(force_bytes) *
          static_cast<double>(disturbance_varies ? threads : substep_counts.size());
  const bool tables = table_bytes <= static_cast<double>(settings.table_budget_bytes);
  std::optional<PrecomputedInputs> reference;
  if (tables) {
    reference =
        precompute_inputs(s.trajectory, Disturbance{}, s.simulation, run_substeps(s), threads);
  }
  std::map<int, PrecomputedInputs> shared_force;
  if (tables && !disturbance_varies) {
    for (const SampleDraw& d : rows.draws) {
      const int n = run_substeps(s, d.truth);
      if (n <= kMaxSubsteps && !shared_force.count(n)) {  // a stiffer sample fails alone
        shared_force.emplace(n, precompute_force(*reference, s.disturbance, n, threads));
      }
    }
  }

  rows.runs.resize(rows.draws.size() * controllers.size());
  std::atomic<std::size_t> done{0};
  const std::size_t total_runs = rows.runs.size();
  auto job = [&](std::size_t i) {
    const Scenario sample = apply_draw(s, rows.draws[i]);
    const int n = run_substeps(sample);
    if (n > kMaxSubsteps) {  // a drawn plant too stiff for the period: its runs fail, with why
      std::string why;
      try {
        check_substeps(make_plant(sample), sample.simulation);
      } catch (const std::invalid_argument& e) {
        why = e.what();
      }
      for (std::size_t c = 0; c < controllers.size(); ++c) {
        SampleRun& out = rows.runs[i * controllers.size() + c];
        out.sample = rows.draws[i].index;
        out.controller = controllers[c];
        out.completed = false;
        out.failure = why;
      }
      return;
    }
    std::optional<PrecomputedInputs> own;
    if (tables && disturbance_varies) own = precompute_force(*reference, sample.disturbance, n);
    const PrecomputedInputs* inputs = !tables ? nullptr : own ? &*own : &shared_force.at(n);
    SimulationConfig cfg = sample.simulation;
    cfg.record = false;
    for (std::size_t c = 0; c < controllers.size(); ++c) {
      SampleRun& out = rows.runs[i * controllers.size() + c];
      out.sample = rows.draws[i].index;
      out.controller = controllers[c];
      if (stop_requested()) {
        out.completed = false;
        out.failure = kInterruptedFailure;
        continue;
      }
      try {
        const PlantModel plant = make_plant(sample);
        const std::unique_ptr<Controller> ctrl = make_controller(sample, controllers[c]);
        const SimulationResult r = simulate(plant, sample.nominal_parameters, *ctrl,
                                            sample.trajectory, sample.disturbance, cfg, inputs);
        out.metrics = r.metrics;
        out.completed = r.completed;
        out.failure = r.failure;
      } catch (const std::exception& e) {  // a drawn plant that is not physical
        out.completed = false;
        out.failure = e.what();
      }
    }
  };
  parallel_for_each_index(rows.draws.size(), threads, [&](std::size_t i) {
    job(i);
    const std::size_t d = done.fetch_add(controllers.size()) + controllers.size();
    if (settings.progress) settings.progress(d, total_runs);
  });
  return rows;
}

std::vector<ControllerSummary> summarize(const MonteCarloRows& rows) {
  const auto controllers = rows.header.at("controllers").get<std::vector<std::string>>();
  const double u_sat = rows.header.at("u_sat_V").get<double>();
  std::vector<ControllerSummary> out;
  for (const std::string& c : controllers) {
    ControllerSummary cs;
    cs.controller = c;
    std::vector<const SampleRun*> done;
    std::size_t exceeded = 0;
    for (const SampleRun& r : rows.runs) {
      if (r.controller != c) continue;
      ++cs.samples;
      if (r.metrics.max_abs_u_cmd_V > u_sat) ++exceeded;
      if (r.completed) {
        done.push_back(&r);
      } else {
        cs.failed_samples.push_back(r.sample);
      }
    }
    cs.completed = done.size();
    cs.exceeded_u_sat_share =
        cs.samples ? static_cast<double>(exceeded) / static_cast<double>(cs.samples) : 0.0;
    for (const std::string& name : summary_metrics()) {
      MetricDistribution d;
      d.metric = name;
      std::vector<double> v;
      double worst = -std::numeric_limits<double>::infinity();
      for (const SampleRun* r : done) {
        const std::optional<double> x = metric_value(r->metrics, name);
        if (!x) continue;
        v.push_back(*x);
        if (*x > worst) {
          worst = *x;
          d.worst_sample = r->sample;
        }
      }
      if (v.empty()) continue;
      d.count = v.size();
      double sum = 0;
      for (const double x : v) sum += x;
      d.mean = sum / static_cast<double>(v.size());
      double ss = 0;
      for (const double x : v) ss += (x - d.mean) * (x - d.mean);
      d.std = v.size() > 1 ? std::sqrt(ss / static_cast<double>(v.size() - 1)) : 0.0;
      std::sort(v.begin(), v.end());
      d.min = v.front();
      d.max = v.back();
      d.p05 = percentile(v, 0.05);
      d.p50 = percentile(v, 0.50);
      d.p95 = percentile(v, 0.95);
      cs.metrics.push_back(d);
    }
    out.push_back(std::move(cs));
  }
  return out;
}

json montecarlo_json(const MonteCarloRows& rows, const std::vector<ControllerSummary>& summary) {
  json j;
  j["study"] = rows.header;
  // The box of θ the samples span, as factors of the nominal θ.
  const Theta nominal = theta_from(plant_from_json(rows.header.at("nominal")));
  std::array<double, 3> lo{1e300, 1e300, 1e300}, hi{-1e300, -1e300, -1e300};
  for (const SampleDraw& d : rows.draws) {
    const std::array<double, 3> f{d.theta.theta1 / nominal.theta1, d.theta.theta2 / nominal.theta2,
                                  d.theta.theta3 / nominal.theta3};
    for (std::size_t i = 0; i < 3; ++i) {
      lo[i] = std::min(lo[i], f[i]);
      hi[i] = std::max(hi[i], f[i]);
    }
  }
  j["theta_over_nominal"] = {
      {"theta1", {lo[0], hi[0]}}, {"theta2", {lo[1], hi[1]}}, {"theta3", {lo[2], hi[2]}}};
  const std::string source = rows.header.at("source").get<std::string>();
  const std::string seed = std::to_string(rows.header.at("seed").get<std::uint64_t>());
  for (const ControllerSummary& cs : summary) {
    json c;
    c["samples"] = cs.samples;
    c["completed"] = cs.completed;
    c["failed_samples"] = cs.failed_samples;
    c["exceeded_u_sat_share"] = cs.exceeded_u_sat_share;
    for (const MetricDistribution& d : cs.metrics) {
      c["metrics"][d.metric] = {
          {"count", d.count}, {"mean", d.mean}, {"std", d.std},
          {"min", d.min},     {"p05", d.p05},   {"p50", d.p50},
          {"p95", d.p95},     {"max", d.max},   {"worst_sample", d.worst_sample}};
    }
    const auto worst = std::find_if(cs.metrics.begin(), cs.metrics.end(),
                                    [](const auto& d) { return d.metric == "max_abs_error_m"; });
    if (worst != cs.metrics.end()) {
      std::string replay = "hyservo run ";
      replay.append(source).append(" --controller ").append(cs.controller);
      replay.append(" --sample ").append(std::to_string(worst->worst_sample));
      replay.append(" --seed ").append(seed);
      c["replay_worst"] = replay;
    }
    j["controllers"][cs.controller] = c;
  }
  std::vector<std::string> names;
  names.reserve(summary.size());
  for (const ControllerSummary& cs : summary) names.push_back(cs.controller);
  j["schema"] = {{"metrics", metrics_schema()}, {"controllers", controller_styles(names)}};
  return j;
}

std::string samples_csv(const MonteCarloRows& rows) {
  std::vector<std::string> keys;
  for (const auto& sp : rows.header.at("uncertainty").at("plant")) keys.push_back(sp.at("key"));
  std::string out = "sample,controller,completed";
  for (const auto& k : keys) out += "," + k;
  out +=
      ",theta1_V_s3_per_m,theta2_V_s_per_m,theta3_V_s2_per_m,amplitude_scale,frequency_scale,"
      "start_shift_s,noise_seed";
  for (const auto& m : summary_metrics()) out += "," + m;
  out += ",failure\n";
  std::map<std::uint64_t, const SampleDraw*> draws;
  for (const SampleDraw& d : rows.draws) draws[d.index] = &d;
  for (const SampleRun& r : rows.runs) {
    const SampleDraw& d = *draws.at(r.sample);
    out += std::to_string(r.sample) + "," + r.controller + "," + (r.completed ? "1" : "0");
    // One field: a number in round-trip form, or empty when there is none.
    auto field = [&out](std::optional<double> v) {
      out += ',';
      if (v) append_number(out, *v);
    };
    for (const auto& k : keys) field(d.truth.*plant_parameter(k));
    for (const double v : {d.theta.theta1, d.theta.theta2, d.theta.theta3, d.amplitude_scale,
                           d.frequency_scale, d.start_shift_s}) {
      field(v);
    }
    out += ',' + std::to_string(d.noise_seed);
    for (const auto& m : summary_metrics()) field(metric_value(r.metrics, m));
    std::string failure = r.failure;
    std::replace(failure.begin(), failure.end(), '"', '\'');
    out += ",\"" + failure + "\"\n";
  }
  return out;
}

}  // namespace hyservo
