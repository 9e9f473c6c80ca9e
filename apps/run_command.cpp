// hyservo run: a scenario's controllers into a results folder (results_folder.hpp owns it).
#include <filesystem>
#include <iostream>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "hyservo/hyservo.hpp"
#include "signals.hpp"
#include "study_commands.hpp"

namespace hyservo::cli {
namespace {

namespace fs = std::filesystem;

// The scenario as asked for: file or built-in, overrides, a Monte Carlo sample's plant.
std::optional<Scenario> scenario_to_run(const RunOptions& o) {
  Scenario scenario;
  try {
    std::vector<ScenarioOverride> overrides;
    for (const auto& t : o.set) overrides.push_back(parse_override(t));
    scenario = o.scenario.empty() ? parse_scenario(default_scenario_text(),
                                                   "<built-in consistent-case1>", overrides)
                                  : load_scenario(o.scenario, overrides);
  } catch (const ScenarioError& e) {
    std::cerr << "hyservo run: " << failure_text(e) << "\n";
    return std::nullopt;
  }
  if (o.seed && !o.sample) {
    std::cerr << "hyservo run: --seed needs --sample (it is the seed of the Monte Carlo sample)\n";
    return std::nullopt;
  }
  if (o.sample) {
    try {
      const std::uint64_t seed =
          o.seed.value_or(scenario.uncertainty ? scenario.uncertainty->seed : std::uint64_t{1});
      scenario = apply_draw(scenario, draw_sample(scenario, seed, *o.sample));
    } catch (const ScenarioError& e) {
      std::cerr << "hyservo run: --sample " << *o.sample << ": " << failure_text(e) << "\n";
      return std::nullopt;
    }
  }
  return scenario;
}

void print_outcome(const Scenario& scenario, const ScenarioRun& result, const fs::path& out,
                   const RunSettings& settings, const std::string& format) {
  std::cout << metrics_table({summary_json(scenario, result.results)});
  for (const auto& c : result.claims) {
    std::cout << "claim " << c.id << " (" << c.claim << "): " << verdict_name(c.verdict) << " -- "
              << c.evidence << "\n";
  }
  std::cout << "wrote " << (out / "summary.json").string() << " and "
            << (settings.series ? result.results.size() : 0) << " "
            << (format == "both"  ? "CSV and .mat"
                : format == "mat" ? ".mat"
                                  : "CSV")
            << " file(s)\n";
}

}  // namespace

CLI::App* add_run_command(CLI::App& app, RunOptions& o) {
  CLI::App* run = app.add_subcommand(
      "run",
      "Run a scenario with its controllers; write DIR/<controller>.csv and DIR/summary.json");
  run->add_option("scenario", o.scenario,
                  "Scenario TOML file (default: the built-in consistent Case 1)");
  run->add_option("--controller", o.controllers,
                  "Comma-separated controllers to run (default: all the scenario defines); " +
                      controllers_help());
  run->add_option("--out", o.out, "Output folder (default: results/<scenario name>)");
  run->add_option("--every", o.every,
                  "Store every N-th controller period in the CSV (default: the smallest N that "
                  "keeps a run within " +
                      std::to_string(static_cast<long>(hyservo::kDefaultSeriesSteps) + 1) +
                      " rows; 1: every period)")
      ->check(CLI::Range(1, 1000000));
  run->add_flag("--quiet", o.quiet, "Print no table");
  run->add_flag("--strict", o.strict, "Refuse a scenario with plausibility warnings");
  run->add_flag("--force", o.force,
                "Replace an earlier run in the output folder (otherwise such a folder is refused)");
  run->add_option("--format", o.format,
                  "Time-series files: csv (streamed), mat (MATLAB, one N x 1 double per column and "
                  "the summary as a struct), or both")
      ->check(CLI::IsMember({"csv", "mat", "both"}));
  run->add_flag("--no-series", o.no_series,
                "Store no time series and write no CSV (metrics and summary.json only)");
  run->add_option("--sample", o.sample,
                  "Replay Monte Carlo sample K of the scenario's [uncertainty] exactly (as "
                  "hyservo montecarlo ran it)")
      ->check(CLI::NonNegativeNumber);
  run->add_option("--seed", o.seed, "Seed of --sample (default: [uncertainty] seed)")
      ->check(CLI::NonNegativeNumber);
  run->add_option("--set", o.set,
                  "KEY=VALUE: change one scenario value before it is checked (repeatable; keys "
                  "as in the file: simulation.initial.position_m=0.005)");
  return run;
}

int run_command(const RunOptions& o) {
  const std::optional<Scenario> loaded = scenario_to_run(o);
  if (!loaded) return kExitBadInput;
  const Scenario& scenario = *loaded;
  if (!report_plausibility("run", scenario, o.strict)) return kExitBadInput;
  std::vector<std::string> names =
      o.controllers.empty() ? scenario.controllers : split_list(o.controllers);
  for (const auto& n : names) {
    try {
      (void)make_controller(scenario, n);
    } catch (const std::exception& e) {
      std::cerr << "hyservo run: --controller " << n << ": " << failure_text(e) << "\n";
      return kExitBadInput;
    }
  }
  const fs::path out = o.out.empty() ? fs::path("results") / scenario.name : fs::path(o.out);
  // The new run goes to a staging folder; the earlier one (if --force) is replaced only once
  // this one has finished, and only by what hyservo wrote.
  const std::unique_ptr<ResultsFolder> folder =
      open_output("run", out, o.force, {"*.csv", "*.mat", "summary.json", "check.json"});
  if (!folder) return kExitBadInput;
  RunSettings settings;
  settings.controllers = names;
  settings.series = !o.no_series;
  settings.record_every = o.every;
  settings.format = *series_format(o.format);  // CLI11 checked the choice
  ScenarioRun result;
  try {
    result = run_scenario(scenario, settings, folder->staging());
  } catch (const std::invalid_argument& e) {
    std::cerr << "hyservo run: " << scenario.source << ": " << failure_text(e) << "\n";
    return kExitBadInput;
  } catch (const std::exception& e) {
    std::cerr << "hyservo run: " << failure_text(e) << "; the output folder is as it was\n";
    return kExitRunFailed;
  }
  if (stop_signal()) return interrupted_exit("run");
  const bool replaced = !folder->earlier_files().empty();
  if (const int code = commit_output("run", *folder); code != kExitOk) return code;
  if (replaced && !o.quiet) std::cout << "replaced the earlier run in " << out.string() << "\n";
  if (const auto& b = result.failed_bound13) {
    std::cerr << "hyservo run: warning: " << scenario.name
              << ": the bound (13) fails: u_bar = " << b->u_bar_V
              << " V > u_sat = " << scenario.simulation.u_sat_V
              << " V, so SRISE's command is not guaranteed within the limit\n";
  }
  for (const auto& r : result.results) {
    if (!r.completed) {
      std::cerr << "hyservo run: " << scenario.name << " / " << r.controller << ": " << r.failure
                << "\n";
    }
  }
  if (!o.quiet) print_outcome(scenario, result, out, settings, o.format);
  return result.all_completed() ? kExitOk : kExitRunFailed;
}

}  // namespace hyservo::cli
