// A benchmark suite run step by step into its folder, and its scorecard (benchmark.hpp).
#include <charconv>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "hyservo/core/hash.hpp"
#include "hyservo/core/interrupt.hpp"
#include "hyservo/core/version.hpp"
#include "hyservo/io/json_input.hpp"
#include "hyservo/io/output.hpp"
#include "hyservo/io/results_folder.hpp"
#include "hyservo/io/run.hpp"
#include "hyservo/registry.hpp"
#include "hyservo/scenario/scenario.hpp"
#include "hyservo/studies/batch.hpp"
#include "hyservo/studies/benchmark.hpp"
#include "hyservo/studies/frequency_response.hpp"
#include "hyservo/studies/montecarlo.hpp"
#include "hyservo/studies/tune.hpp"

namespace hyservo {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

std::string read_text(const fs::path& p, const std::string& what) {
  std::ifstream in(p);
  if (!in) throw std::invalid_argument(p.string() + ": cannot read " + what);
  std::ostringstream os;
  os << in.rdbuf();
  return os.str();
}

std::string digest(const std::string& text) {
  const std::uint64_t h = Fnv1a().add(text).value();
  char buf[20];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
  return buf;
}

// A [controllers.NAME] table with every declared default written out (so that a tuning can
// replace them in the text); a field without a default is left for the parser to ask for.
std::string default_table(const std::string& controller) {
  std::string t =
      "\n# added by hyservo benchmark: the controller's declared defaults\n"
      "[controllers." +
      controller + "]\n";
  for (const FieldInfo& f : controller_spec(controller).fields) {
    const std::optional<double> v = f.default_value.optional();
    if (!v) continue;
    std::string value;
    switch (f.kind) {
      case FieldKind::boolean:
        value = *v != 0.0 ? "true" : "false";
        break;
      case FieldKind::choice:
        value = "\"" + std::string(f.choices[static_cast<std::size_t>(*v)]) + "\"";
        break;
      case FieldKind::integer:
        value = std::to_string(static_cast<long long>(*v));
        break;
      case FieldKind::real: {
        char buf[32];  // round trip: the default exactly
        value.assign(buf, std::to_chars(buf, buf + sizeof buf, *v).ptr);
        break;
      }
    }
    t += std::string(f.name) + " = " + value + "\n";
  }
  return t;
}

// A step's scenario: its text (a tuned one from the folder of the step that tuned it), with a
// table of declared defaults for each controller it does not define.
struct StepScenario {
  std::string text, source;
  Scenario scenario;
};

StepScenario step_scenario(const BenchmarkSuite& suite, const BenchmarkStep& step,
                           const std::vector<std::string>& controllers, const fs::path& dir) {
  StepScenario out;
  const std::string tuned = "tuned:";
  if (step.scenario.rfind(tuned, 0) == 0) {
    const fs::path p = dir / "steps" / step.scenario.substr(tuned.size()) / "tuned.toml";
    out.text = read_text(p, "the tuned scenario");
    out.source = p.string();
  } else {
    const fs::path p = (suite.folder / step.scenario).lexically_normal();
    out.text = read_text(p, "the scenario of step " + step.name);
    out.source = p.string();
  }
  std::vector<ScenarioOverride> overrides;
  for (const std::string& o : step.set) overrides.push_back(parse_override(o));
  const Scenario as_written = parse_scenario(out.text, out.source, overrides);
  for (const std::string& c : controllers) {
    if (!as_written.find_controller(c)) out.text += default_table(c);
  }
  out.scenario = parse_scenario(out.text, out.source, overrides);
  return out;
}

json controllers_of(const json& doc, const std::vector<std::string>& controllers) {
  json out = json::object();
  for (const std::string& c : controllers) {
    if (doc.contains("controllers") && doc["controllers"].contains(c))
      out[c] = doc["controllers"][c];
  }
  return out;
}

// The step's controllers in the scenario's order (its own tables, then the added ones), so that
// a run or a study writes the files `hyservo run` and `hyservo montecarlo` write.
std::vector<std::string> in_scenario_order(const Scenario& s,
                                           const std::vector<std::string>& controllers) {
  std::vector<std::string> out;
  for (const std::string& c : s.controllers) {
    if (std::find(controllers.begin(), controllers.end(), c) != controllers.end()) out.push_back(c);
  }
  return out;
}

// A batch over the step's grid (`hyservo batch`'s batch.csv); each controller's entry holds its
// variants' metrics, the largest of each metric over the variants that completed, and how many
// stopped.
json batch_step(const BenchmarkStep& step, const StepScenario& in,
                const std::vector<std::string>& controllers, int threads, const fs::path& staging) {
  std::vector<GridAxis> axes;
  for (const std::string& g : step.grid) axes.push_back(parse_grid_axis(g));
  const auto variants = grid_variants(axes);
  std::vector<ScenarioOverride> base;
  for (const std::string& o : step.set) base.push_back(parse_override(o));
  std::vector<Scenario> scenarios;
  for (const auto& v : variants) {
    std::vector<ScenarioOverride> all = base;
    all.insert(all.end(), v.begin(), v.end());
    scenarios.push_back(parse_scenario(in.text, in.source, all));
  }
  const std::vector<BatchRun> runs = run_batch(scenarios, controllers, threads);
  if (stop_requested()) return nullptr;
  write_file_atomically(staging / "batch.csv", batch_csv(axes, variants, runs));
  json out = json::object();
  for (const std::string& c : controllers) {
    out[c] = {{"variants", json::array()}, {"worst", json::object()}, {"stopped_variants", 0}};
  }
  for (const BatchRun& r : runs) {
    json& entry = out[r.controller];
    const json metrics = metrics_json(r.metrics);
    json row = metrics;
    for (const ScenarioOverride& o : variants[r.variant]) {  // the grid's value: 10, not "10"
      const json v = parse_json_input_or_discarded(o.value);
      row[o.key] = v.is_discarded() ? json(o.value) : v;
    }
    row["completed"] = r.completed;
    entry["variants"].push_back(row);
    if (!r.completed) {
      entry["stopped_variants"] = entry["stopped_variants"].get<int>() + 1;
      continue;
    }
    for (const auto& [k, v] : metrics.items()) {
      if (!v.is_number()) continue;
      json& w = entry["worst"][k];
      if (w.is_null() || v.get<double>() > w.get<double>()) w = v;
    }
  }
  return out;
}

// A run step: the scenario's controllers run, each into its files; their summary entries.
json scenario_run_step(const BenchmarkStep& step, const StepScenario& in,
                       const std::vector<std::string>& controllers, const fs::path& staging) {
  RunSettings settings;
  settings.controllers = in_scenario_order(in.scenario, controllers);
  settings.series = step.series_every > 0;
  settings.record_every = step.series_every;
  (void)run_scenario(in.scenario, settings, staging);
  if (stop_requested()) return nullptr;
  return controllers_of(json::parse(read_text(staging / "summary.json", "summary.json")),
                        controllers);
}

// As `hyservo freqresp` with its defaults: up to min(1000 Hz, highest_analysed_Hz(T_s)).
json freqresp_step(const StepScenario& in, const std::vector<std::string>& controllers,
                   const fs::path& staging) {
  FrequencyResponseOptions options;
  options.to_Hz = std::min(1000.0, highest_analysed_Hz(in.scenario.simulation.period_s));
  std::vector<LoopAnalysis> analyses;
  for (const std::string& c : in_scenario_order(in.scenario, controllers)) {
    analyses.push_back(analyse_loop(in.scenario, c, options));
    if (stop_requested()) return nullptr;
  }
  const json j = frequency_response_json(in.scenario, options, analyses);
  write_file_atomically(staging / "freqresp.csv", frequency_response_csv(analyses));
  write_file_atomically(staging / "freqresp.json", j.dump(2) + "\n");
  return controllers_of(j, controllers);
}

json montecarlo_step(const BenchmarkStep& step, const StepScenario& in,
                     const std::vector<std::string>& controllers, int threads,
                     const fs::path& staging) {
  MonteCarloSettings settings;
  settings.seed = step.seed;
  settings.samples = step.samples;
  settings.controllers = in_scenario_order(in.scenario, controllers);
  settings.threads = threads;
  const MonteCarloRows rows = run_montecarlo(in.scenario, settings);
  if (stop_requested()) return nullptr;
  const json j = montecarlo_json(rows, summarize(rows));
  write_stream_atomically(staging / "samples.csv",
                          [&rows](std::ostream& out) { write_samples_csv(out, rows); });
  write_file_atomically(staging / "montecarlo.json", j.dump(2) + "\n");
  return controllers_of(j, controllers);
}

// Every controller in turn, each from the scenario the one before left: the same objective,
// tuning set, budget and constraints for all.
json tune_step(const BenchmarkSuite& suite, const BenchmarkStep& step, StepScenario& in,
               const std::vector<std::string>& controllers, int threads, const fs::path& staging) {
  json out = json::object();
  for (const std::string& c : controllers) {
    TuneSettings settings;
    settings.controller = c;
    settings.objective =
        step.objective == "rms" ? TuneObjective::rms_error : TuneObjective::max_error;
    settings.samples = step.samples;
    settings.seed = step.seed;
    settings.max_evaluations = step.max_evaluations;
    settings.max_variation_V_per_s = step.max_variation_per_u_sat * in.scenario.simulation.u_sat_V;
    settings.require_lambda_pd = !step.lambda_report_only;
    settings.allow_saturation = step.allow_saturation;
    settings.threads = threads;
    TuneResult r;
    try {
      r = tune(in.scenario, settings);
    } catch (const std::invalid_argument& e) {
      out[c] = {{"tuned", false}, {"not_tuned", e.what()}};  // no tunable gains, say
      continue;
    }
    if (stop_requested()) return nullptr;
    json j = tune_json(in.scenario, settings, r, 0.0);
    j.erase("wall_s");
    j["tuned"] = r.found_feasible;
    write_file_atomically(staging / ("tune-" + c + ".json"), j.dump(2) + "\n");
    if (r.found_feasible) {
      in.text =
          tuned_scenario_text(in.text, in.source, in.scenario, c, r.after,
                              tuned_comment("hyservo benchmark " + suite.source, settings, r));
      in.scenario = parse_scenario(in.text, in.source);
    }
    out[c] = j;
  }
  write_file_atomically(staging / "tuned.toml", in.text);
  return out;
}

// Runs a step into `staging`; returns each controller's entry, or null when stopped.
json run_step(const BenchmarkSuite& suite, const BenchmarkStep& step, StepScenario& in,
              const std::vector<std::string>& controllers, int threads, const fs::path& staging) {
  switch (step.kind) {
    case BenchmarkStepKind::run:
      return scenario_run_step(step, in, controllers, staging);
    case BenchmarkStepKind::batch:
      return batch_step(step, in, in_scenario_order(in.scenario, controllers), threads, staging);
    case BenchmarkStepKind::freqresp:
      return freqresp_step(in, controllers, staging);
    case BenchmarkStepKind::montecarlo:
      return montecarlo_step(step, in, controllers, threads, staging);
    case BenchmarkStepKind::tune:
      break;
  }
  return tune_step(suite, step, in, controllers, threads, staging);
}

// DIR is new, or a benchmark folder of this suite (DIR/benchmark.json says which).
void claim_folder(const BenchmarkSuite& suite, const fs::path& dir) {
  fs::create_directories(dir);
  const fs::path marker = dir / "benchmark.json";
  if (fs::exists(marker)) {
    const json m =
        parse_json_input_or_discarded(read_text(marker, "the benchmark folder's marker"));
    if (m.is_discarded() || m.value("suite", "") != suite.name) {
      throw std::invalid_argument(dir.string() + " holds another benchmark (" + marker.string() +
                                  "): choose another --out");
    }
    return;
  }
  for (const auto& e : fs::directory_iterator(dir)) {
    if (e.path().filename().string().rfind(".hyservo", 0) != 0) {
      throw std::invalid_argument(dir.string() +
                                  " exists and is not a benchmark folder: choose another --out");
    }
  }
  write_file_atomically(marker,
                        json{{"suite", suite.name}, {"source", suite.source}}.dump(2) + "\n");
}

std::vector<std::string> with_extra(std::vector<std::string> all,
                                    const BenchmarkSettings& settings) {
  for (const std::string& c : settings.extra_controllers) {
    if (std::find(all.begin(), all.end(), c) == all.end()) all.push_back(c);
  }
  return all;
}

}  // namespace

std::vector<std::string> benchmark_controllers(const BenchmarkSuite& suite,
                                               const BenchmarkSettings& settings) {
  return with_extra(suite.controllers, settings);
}

std::vector<std::string> step_controllers(const BenchmarkStep& step,
                                          const BenchmarkSettings& settings) {
  return with_extra(step.controllers, settings);
}

BenchmarkOutcome run_benchmark(const BenchmarkSuite& suite, const BenchmarkSettings& settings,
                               const fs::path& dir) {
  const std::vector<std::string> controllers = benchmark_controllers(suite, settings);
  claim_folder(suite, dir);
  ResultsFolder top(dir, {.replace = true, .command = "benchmark", .set = "-benchmark"});
  auto log = [&](const std::string& line) {
    if (settings.log) settings.log(line);
  };
  BenchmarkOutcome outcome;
  json results = json::object();
  for (const BenchmarkStep& step : suite.steps) {
    const std::vector<std::string> runs =
        step.controllers.empty() ? controllers : step_controllers(step, settings);
    StepScenario in = step_scenario(suite, step, runs, dir);
    const std::string inputs = digest(std::string(kVersion) + "\n" + step.declaration().dump() +
                                      "\n" + json(runs).dump() + "\n" + in.text);
    const fs::path step_dir = dir / "steps" / step.name;
    const fs::path result_file = step_dir / "result.json";
    bool changed = false;
    if (fs::exists(result_file)) {
      const json earlier = parse_json_input_or_discarded(read_text(result_file, "a step's result"));
      changed = earlier.is_discarded() || earlier.value("inputs", "") != inputs;
      if (changed && !settings.redo_changed) {
        throw std::invalid_argument(
            result_file.string() +
            " was made from other inputs (the suite, its scenarios, the "
            "controllers or hyservo changed): choose another --out, or --force to redo it");
      }
      if (!changed) {
        log("step " + step.name + ": kept from before");
        outcome.kept.push_back(step.name);
        results[step.name] = earlier;
        continue;
      }
    }
    log("step " + step.name + ": " + step.declaration().value("kind", "") + " of " + in.source +
        (changed ? " (its inputs changed: redone)" : ""));
    const auto start = std::chrono::steady_clock::now();
    ResultsFolder folder(step_dir, {.replace = changed, .command = "benchmark"});
    const json entries = run_step(suite, step, in, runs, settings.threads, folder.staging());
    if (entries.is_null()) {
      outcome.interrupted = true;
      return outcome;  // the step's folder as it was: redone on the next start
    }
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    json result = {{"step", step.name},
                   {"inputs", inputs},
                   {"scenario", in.source},
                   {"seconds", seconds},
                   {"controllers", entries}};
    write_file_atomically(folder.staging() / "result.json", result.dump(2) + "\n");
    folder.commit();
    outcome.ran.push_back(step.name);
    results[step.name] = std::move(result);
  }
  outcome.scorecard = benchmark_scorecard(suite, controllers, results);
  write_file_atomically(top.staging() / "scorecard.json", outcome.scorecard.dump(2) + "\n");
  write_file_atomically(top.staging() / "scorecard.md", scorecard_markdown(outcome.scorecard));
  top.commit();
  return outcome;
}

}  // namespace hyservo
