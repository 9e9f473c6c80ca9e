// Monte Carlo results: the distributions of each controller's metrics over the samples
// (summarize), montecarlo.json and samples.csv.
#include <algorithm>
#include <cmath>
#include <map>
#include <optional>
#include <ostream>
#include <sstream>
#include <string>
#include <vector>

#include "hyservo/io/output.hpp"
#include "hyservo/studies/montecarlo.hpp"

namespace hyservo {

using nlohmann::json;

namespace {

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

void sample_rows(const MonteCarloRows& rows, RowSink& sink) {
  std::vector<std::string> keys;
  for (const auto& sp : rows.header.at("uncertainty").at("plant")) keys.push_back(sp.at("key"));
  std::vector<std::string> names = {"sample", "controller", "completed"};
  names.insert(names.end(), keys.begin(), keys.end());
  for (const char* n : {"theta1_V_s3_per_m", "theta2_V_s_per_m", "theta3_V_s2_per_m",
                        "amplitude_scale", "frequency_scale", "start_shift_s", "noise_seed"}) {
    names.emplace_back(n);
  }
  for (const auto& m : summary_metrics()) names.emplace_back(m);
  names.emplace_back("failure");
  sink.columns(names);
  std::map<std::uint64_t, const SampleDraw*> draws;
  for (const SampleDraw& d : rows.draws) draws[d.index] = &d;
  for (const SampleRun& r : rows.runs) {
    const SampleDraw& d = *draws.at(r.sample);
    sink.count(r.sample);
    sink.text(r.controller);
    sink.count(r.completed ? 1 : 0);
    for (const auto& k : keys) sink.number(d.truth.*plant_parameter(k));
    for (const double v : {d.theta.theta1, d.theta.theta2, d.theta.theta3, d.amplitude_scale,
                           d.frequency_scale, d.start_shift_s}) {
      sink.number(v);
    }
    sink.count(d.noise_seed);
    for (const auto& m : summary_metrics()) sink.number(metric_value(r.metrics, m));
    std::string failure = r.failure;
    std::replace(failure.begin(), failure.end(), '"', '\'');
    sink.text(failure, true);
    sink.end_row();
  }
}

void write_samples_csv(std::ostream& os, const MonteCarloRows& rows) {
  CsvRows csv(&os);  // written in pieces of about 1 MB: the file is never held whole
  sample_rows(rows, csv);
  csv.finish();
}

std::string samples_csv(const MonteCarloRows& rows) {
  std::ostringstream out;
  write_samples_csv(out, rows);
  return out.str();
}

}  // namespace hyservo
