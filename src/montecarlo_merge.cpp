// A Monte Carlo shard's partial result (partial-I-of-N.json), read back, and the merge of
// partials into the rows one whole run gives.
#include <cmath>
#include <map>
#include <stdexcept>

#include "hyservo/montecarlo.hpp"
#include "hyservo/output.hpp"

namespace hyservo {

using nlohmann::json;

namespace {

json draw_json(const SampleDraw& d) {
  return json{{"index", d.index},
              {"truth", plant_json(d.truth)},
              {"theta", theta_json(d.theta)},
              {"amplitude_scale", d.amplitude_scale},
              {"frequency_scale", d.frequency_scale},
              {"start_shift_s", d.start_shift_s},
              {"noise_seed", d.noise_seed}};
}

}  // namespace

json partial_json(const MonteCarloRows& rows) {
  json j;
  j["format"] = "hyservo-montecarlo-partial-1";
  j["study"] = rows.header;
  j["shard"] = shard_json(rows.shard);
  json draws = json::array();
  for (const SampleDraw& d : rows.draws) draws.push_back(draw_json(d));
  j["draws"] = draws;
  json runs = json::array();
  for (const SampleRun& r : rows.runs) {
    runs.push_back(json{{"sample", r.sample},
                        {"controller", r.controller},
                        {"completed", r.completed},
                        {"failure", r.failure},
                        {"metrics", metrics_json(r.metrics)}});
  }
  j["runs"] = runs;
  return j;
}

namespace {

// A field of the partial's JSON, present and of the type expected, or a message naming it.
const json& field(const json& j, const char* key, const char* name, json::value_t type) {
  if (!j.is_object() || !j.contains(key)) {
    throw std::invalid_argument(std::string(name) + ": missing");
  }
  const json& v = j.at(key);
  if (v.type() != type) throw std::invalid_argument(std::string(name) + ": of the wrong type");
  return v;
}

long integer(const json& j, const char* key, const char* name, long min) {
  if (!j.is_object() || !j.contains(key)) {
    throw std::invalid_argument(std::string(name) + ": missing");
  }
  const json& v = j.at(key);
  if (!v.is_number_integer() || v.get<long long>() < min) {
    throw std::invalid_argument(std::string(name) + " = " + v.dump() +
                                ": expected an integer >= " + std::to_string(min));
  }
  return v.get<long>();
}

// What a run can have measured: finite, non-negative, max >= rms, shares in [0, 1].
void check_metrics(const SampleRun& r) {
  const std::string where = "the run of " + r.controller + " on sample " + std::to_string(r.sample);
  const Metrics& m = r.metrics;
  for (const MetricInfo& info : kMetrics) {
    const std::optional<double> v = metric_value(m, info);
    if (v && (!std::isfinite(*v) || *v < 0.0)) {
      throw std::invalid_argument(where + ": " + std::string(info.name) + " = " +
                                  std::to_string(*v) + ": not a value a run gives");
    }
  }
  auto share = [&](const char* name, std::optional<double> v) {
    if (v && *v > 1.0) {
      throw std::invalid_argument(where + ": " + name + " = " + std::to_string(*v) +
                                  " is beyond 1");
    }
  };
  share("saturated_fraction", m.saturated_fraction);
  share("saturated_fraction_disturbance", m.saturated_fraction_disturbance);
  share("saturated_fraction_before_disturbance", m.saturated_fraction_before_disturbance);
  if (m.rms_error_m > m.max_abs_error_m || m.max_abs_u_V > m.max_abs_u_cmd_V) {
    throw std::invalid_argument(where +
                                ": inconsistent metrics (rms above max, or the applied "
                                "input above the command)");
  }
}

// The study's identity: the header without the scenario's path (the digest identifies the
// scenario text and its overrides, however the path was spelled).
json identity(json header) {
  header.erase("source");
  return header;
}

}  // namespace

MonteCarloRows rows_from_partial(const json& j, const std::string& source) {
  try {
    if (j.value("format", std::string()) != "hyservo-montecarlo-partial-1") {
      throw std::invalid_argument(
          "not a partial result of `hyservo montecarlo --shard` (format is not "
          "hyservo-montecarlo-partial-1)");
    }
    MonteCarloRows rows;
    rows.header = field(j, "study", "study", json::value_t::object);
    const long samples = integer(rows.header, "samples", "study.samples", 1);
    (void)integer(rows.header, "seed", "study.seed", 0);
    for (const json& c :
         field(rows.header, "controllers", "study.controllers", json::value_t::array)) {
      if (!c.is_string()) throw std::invalid_argument("study.controllers: not a list of names");
    }
    const json& shard = field(j, "shard", "shard", json::value_t::object);
    rows.shard =
        Shard{integer(shard, "index", "shard.index", 1), integer(shard, "count", "shard.count", 1)};
    if (rows.shard.index > rows.shard.count || rows.shard.count > samples) {
      throw std::invalid_argument("shard " + std::to_string(rows.shard.index) + "/" +
                                  std::to_string(rows.shard.count) + " of a study of " +
                                  std::to_string(samples) +
                                  " samples: expected 1 <= index <= count <= samples");
    }
    for (const json& d : j.at("draws")) {
      SampleDraw x;
      x.index = d.at("index").get<std::uint64_t>();
      x.truth = plant_from_json(d.at("truth"));
      const json& t = d.at("theta");
      x.theta =
          Theta{t.at("theta1_V_s3_per_m").get<double>(), t.at("theta2_V_s_per_m").get<double>(),
                t.at("theta3_V_s2_per_m").get<double>()};
      x.amplitude_scale = d.at("amplitude_scale").get<double>();
      x.frequency_scale = d.at("frequency_scale").get<double>();
      x.start_shift_s = d.at("start_shift_s").get<double>();
      x.noise_seed = d.at("noise_seed").get<std::uint64_t>();
      rows.draws.push_back(x);
    }
    for (const json& r : j.at("runs")) {
      SampleRun x;
      x.sample = r.at("sample").get<std::uint64_t>();
      x.controller = r.at("controller").get<std::string>();
      x.completed = r.at("completed").get<bool>();
      x.failure = r.at("failure").get<std::string>();
      x.metrics = metrics_from_json(r.at("metrics"));
      check_metrics(x);
      rows.runs.push_back(std::move(x));
    }
    return rows;
  } catch (const json::exception& e) {
    throw std::invalid_argument(source + ": malformed partial result: " + e.what());
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(source + ": " + e.what());
  }
}

MonteCarloRows merge_partials(const std::vector<MonteCarloRows>& parts,
                              const std::vector<std::string>& sources) {
  if (parts.empty()) throw std::invalid_argument("merge: no partial results given");
  const MonteCarloRows& first = parts.front();
  const long samples = first.header.at("samples").get<long>();
  std::vector<int> seen(static_cast<std::size_t>(samples), -1);
  MonteCarloRows out;
  out.header = first.header;
  out.shard = Shard{1, 1};
  std::vector<std::pair<std::uint64_t, std::size_t>> order;  // (first sample, part)
  for (std::size_t p = 0; p < parts.size(); ++p) {
    const json expected = identity(first.header);
    if (identity(parts[p].header) != expected) {
      std::string differ;
      for (const auto& [k, v] : expected.items()) {
        if (parts[p].header.value(k, json()) != v) differ += (differ.empty() ? "" : ", ") + k;
      }
      throw std::invalid_argument("merge: " + sources[p] + " belongs to another study than " +
                                  sources[0] + " (" + (differ.empty() ? "fields" : differ) +
                                  " differ)");
    }
    for (const SampleDraw& d : parts[p].draws) {
      if (d.index >= static_cast<std::uint64_t>(samples)) {
        throw std::invalid_argument("merge: " + sources[p] + " has sample " +
                                    std::to_string(d.index) + ", beyond the study's " +
                                    std::to_string(samples));
      }
      int& owner = seen[d.index];
      if (owner >= 0) {
        throw std::invalid_argument("merge: sample " + std::to_string(d.index) + " is in both " +
                                    sources[static_cast<std::size_t>(owner)] + " and " +
                                    sources[p]);
      }
      owner = static_cast<int>(p);
    }
    order.emplace_back(parts[p].draws.empty() ? 0 : parts[p].draws.front().index, p);
  }
  std::vector<std::uint64_t> missing;
  for (std::size_t k = 0; k < seen.size(); ++k) {
    if (seen[k] < 0) missing.push_back(k);
  }
  if (!missing.empty()) {
    std::string list;
    for (std::size_t i = 0; i < std::min<std::size_t>(missing.size(), 5); ++i) {
      list += (i ? ", " : "") + std::to_string(missing[i]);
    }
    throw std::invalid_argument(
        "merge: " + std::to_string(missing.size()) + " of " + std::to_string(samples) +
        " samples are in no partial (first: " + list + "); a shard is missing");
  }
  // Rows in sample order, exactly as one whole run lays them out.
  std::vector<const SampleDraw*> draws(seen.size());
  for (const auto& part : parts) {
    for (const SampleDraw& d : part.draws) draws[d.index] = &d;
  }
  const auto controllers = first.header.at("controllers").get<std::vector<std::string>>();
  std::map<std::pair<std::uint64_t, std::string>, const SampleRun*> runs;
  for (std::size_t p = 0; p < parts.size(); ++p) {
    for (const SampleRun& r : parts[p].runs) {
      if (r.sample >= seen.size() || seen[r.sample] != static_cast<int>(p)) {
        throw std::invalid_argument("merge: " + sources[p] + " has a run on sample " +
                                    std::to_string(r.sample) + ", which it does not draw");
      }
      if (!runs.emplace(std::make_pair(r.sample, r.controller), &r).second) {
        throw std::invalid_argument("merge: " + sources[p] + " has the run of " + r.controller +
                                    " on sample " + std::to_string(r.sample) + " twice");
      }
    }
  }
  for (const SampleDraw* d : draws) {
    out.draws.push_back(*d);
    for (const std::string& c : controllers) {
      const auto it = runs.find({d->index, c});
      if (it == runs.end()) {
        throw std::invalid_argument("merge: no run of controller " + c + " on sample " +
                                    std::to_string(d->index));
      }
      out.runs.push_back(*it->second);
    }
  }
  return out;
}

void verify_draws(const MonteCarloRows& rows, const Scenario& scenario, const std::string& source) {
  const std::uint64_t digest = rows.header.at("digest").get<std::uint64_t>();
  if (scenario.digest != digest) {
    throw std::invalid_argument("merge: " + source +
                                " is not the study's scenario (its digest differs from the "
                                "partials'); give the file the study was run on");
  }
  const std::uint64_t seed = rows.header.at("seed").get<std::uint64_t>();
  for (const SampleDraw& d : rows.draws) {
    const json recorded = draw_json(d);
    const json derived = draw_json(draw_sample(scenario, seed, d.index));
    if (recorded == derived) continue;
    // Name the first field that differs (a plant parameter by its key).
    std::string field;
    for (const auto& [k, v] : derived.items()) {
      if (recorded.at(k) == v) continue;
      field = k;
      for (const auto& [kk, vv] : v.items()) {
        if (v.is_object() && recorded.at(k).value(kk, json()) != vv) {
          field.append(".").append(kk);
          break;
        }
      }
      break;
    }
    throw std::invalid_argument("merge: sample " + std::to_string(d.index) +
                                ": the recorded draw differs from the one (" + source + ", seed " +
                                std::to_string(seed) + ", index) gives, in " +
                                (field.empty() ? std::string("its fields") : field) +
                                ": a partial was edited or made by another build");
  }
}

}  // namespace hyservo
