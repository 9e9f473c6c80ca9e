// hyservo montecarlo / merge: thin wrappers over montecarlo.hpp.
#include "study_commands.hpp"

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>
#include <utility>

#include "hyservo/hyservo.hpp"
#include "progress_reporter.hpp"
#include "signals.hpp"

namespace hyservo::cli {
std::vector<std::string> split_list(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  for (std::string item; std::getline(ss, item, ',');) {
    if (!item.empty()) out.push_back(item);
  }
  return out;
}

// Opens the output folder for a new result (results_folder.hpp): refused when another process
// writes to it, or when it holds an earlier result and not --force. `set` names a shard's own
// output; `legacy` the files that count as an earlier result in a folder without a manifest.
std::unique_ptr<ResultsFolder> open_output(const char* command, const std::filesystem::path& dir,
                                           bool force, std::vector<std::string> legacy,
                                           std::string set) {
  try {
    return std::make_unique<ResultsFolder>(
        dir, ResultsFolderOptions{force, command, std::move(set), std::move(legacy)});
  } catch (const ResultsFolderError& e) {
    std::cerr << "hyservo " << command << ": --out " << failure_text(e) << "\n";
    return nullptr;
  }
}

// Moves the staged result into place; false (with the message) when that fails.
int commit_output(const char* command, ResultsFolder& folder) {
  if (stop_signal()) return interrupted_exit(command);
  try {
    folder.commit();
    return kExitOk;
  } catch (const std::exception& e) {
    std::cerr << "hyservo " << command << ": " << failure_text(e) << "\n";
    return kExitRunFailed;
  }
}

namespace {

namespace fs = std::filesystem;
using nlohmann::json;

void print_summary(const std::vector<ControllerSummary>& summary, const json& study,
                   std::ostream& os) {
  char buf[400];
  std::snprintf(buf, sizeof buf, "%-6s %7s %6s %8s | %-36s | %-22s | %s\n", "ctrl", "samples",
                "failed", ">u_sat", "max|z1| mm: mean  p50  p95  max (worst)",
                "rms z1 mm: mean p95", "max|u_cmd| V: p95 max");
  os << buf;
  for (const ControllerSummary& c : summary) {
    auto find = [&](const char* name) -> const MetricDistribution* {
      for (const auto& d : c.metrics) {
        if (d.metric == name) return &d;
      }
      return nullptr;
    };
    const MetricDistribution* e = find("max_abs_error_m");
    const MetricDistribution* r = find("rms_error_m");
    const MetricDistribution* u = find("max_abs_u_cmd_V");
    std::string es = "-", rs = "-", us = "-";
    if (e) {
      std::snprintf(buf, sizeof buf, "%.4g %.4g %.4g %.4g (#%llu)", 1e3 * e->mean, 1e3 * e->p50,
                    1e3 * e->p95, 1e3 * e->max, static_cast<unsigned long long>(e->worst_sample));
      es = buf;
    }
    if (r) {
      std::snprintf(buf, sizeof buf, "%.4g %.4g", 1e3 * r->mean, 1e3 * r->p95);
      rs = buf;
    }
    if (u) {
      std::snprintf(buf, sizeof buf, "%.4g %.4g", u->p95, u->max);
      us = buf;
    }
    std::snprintf(buf, sizeof buf, "%-6s %7zu %6zu %7.1f%% | %-36s | %-22s | %s\n",
                  c.controller.c_str(), c.samples, c.failed_samples.size(),
                  100.0 * c.exceeded_u_sat_share, es.c_str(), rs.c_str(), us.c_str());
    os << buf;
  }
  os << "(u_sat = " << study.at("u_sat_V").get<double>() << " V; worst samples replay with "
     << "hyservo run " << study.at("source").get<std::string>() << " --sample K --seed "
     << study.at("seed").get<std::uint64_t>() << ")\n";
}

int write_study(const char* command, ResultsFolder& folder, const MonteCarloRows& rows,
                bool quiet) {
  if (stop_signal()) return interrupted_exit(command);
  const auto summary = summarize(rows);
  const fs::path& dir = folder.dir();
  try {
    write_stream_atomically(folder.staging() / "samples.csv",
                            [&rows](std::ostream& out) { write_samples_csv(out, rows); });
    write_file_atomically(folder.staging() / "montecarlo.json",
                          montecarlo_json(rows, summary).dump(2) + "\n");
  } catch (const std::exception& e) {
    std::cerr << "hyservo " << command << ": " << failure_text(e)
              << "; the output folder is as it was\n";
    return kExitRunFailed;
  }
  if (const int code = commit_output(command, folder); code != kExitOk) return code;
  if (!quiet) {
    print_summary(summary, rows.header, std::cout);
    std::cout << "wrote " << (dir / "montecarlo.json").string() << " and "
              << (dir / "samples.csv").string() << "\n";
  }
  for (const auto& c : summary) {
    if (!c.failed_samples.empty()) return kExitRunFailed;
  }
  return kExitOk;
}

// One shard's rows into its partial file (combined by merge).
int write_shard(const MonteCarloOptions& o, ResultsFolder& folder, const MonteCarloRows& rows,
                const std::string& partial_name, long shards) {
  if (stop_signal()) return interrupted_exit("montecarlo");
  try {
    write_stream_atomically(folder.staging() / partial_name, [&rows](std::ostream& out) {
      write_partial_json(out, rows);
      out << '\n';
    });
  } catch (const std::exception& e) {
    std::cerr << "hyservo montecarlo: " << failure_text(e) << "; the output folder is as it was\n";
    return kExitRunFailed;
  }
  if (const int code = commit_output("montecarlo", folder); code != kExitOk) return code;
  if (!o.quiet) {
    const fs::path& dir = folder.dir();
    std::cout << "wrote " << (dir / partial_name).string() << " (shard " << o.shard
              << "); combine all shards with: hyservo merge " << dir.string() << "/partial-*-of-"
              << shards << ".json --out DIR\n";
  }
  return kExitOk;
}

// The study's settings: the options over the scenario's [uncertainty]; nullopt (after the
// message) for a bad --shard.
std::optional<MonteCarloSettings> study_settings(const MonteCarloOptions& o, const Scenario& s) {
  MonteCarloSettings settings;
  settings.seed = o.seed.value_or(s.uncertainty->seed);
  settings.samples = o.samples.value_or(s.uncertainty->samples);
  settings.controllers = split_list(o.controllers);
  settings.threads = o.threads;
  try {
    if (!o.shard.empty()) settings.shard = parse_shard(o.shard);
  } catch (const std::invalid_argument& e) {
    std::cerr << "hyservo montecarlo: --shard " << failure_text(e) << "\n";
    return std::nullopt;
  }
  return settings;
}

}  // namespace

int montecarlo_command(const MonteCarloOptions& o) {
  Scenario s;
  try {
    s = load_scenario(o.scenario);
  } catch (const ScenarioError& e) {
    std::cerr << "hyservo montecarlo: " << failure_text(e) << "\n";
    return kExitBadInput;
  }
  if (!report_plausibility("montecarlo", s, o.strict)) return kExitBadInput;
  if (!s.uncertainty) {
    std::cerr << "hyservo montecarlo: " << s.source
              << ": the scenario has no [uncertainty] table (the set to draw the true plant "
                 "from; docs/robustness.md shows one)\n";
    return kExitBadInput;
  }
  std::optional<MonteCarloSettings> study = study_settings(o, s);
  if (!study) return kExitBadInput;
  MonteCarloSettings& settings = *study;
  const fs::path dir =
      o.out.empty() ? fs::path("results") / ("montecarlo-" + s.name) : fs::path(o.out);
  const bool partial = settings.shard.count > 1;
  const std::string partial_name = "partial-" + std::to_string(settings.shard.index) + "-of-" +
                                   std::to_string(settings.shard.count) + ".json";
  std::unique_ptr<ResultsFolder> folder;
  MonteCarloRows rows;
  const auto start = std::chrono::steady_clock::now();
  try {
    // Checked before the folder is touched: bad controllers, too many shards, too little memory.
    for (const auto& c : settings.controllers) (void)make_controller(s, c);
    if (settings.shard.count > settings.samples) {
      throw std::invalid_argument("--shard " + o.shard + ": more shards than the " +
                                  std::to_string(settings.samples) + " samples");
    }
    check_montecarlo_fits(s, settings);
    folder = partial ? open_output("montecarlo", dir, o.force, {partial_name},
                                   "-" + partial_name.substr(0, partial_name.size() - 5))
                     : open_output("montecarlo", dir, o.force, {"montecarlo.json", "samples.csv"});
    if (!folder) return kExitBadInput;
    ProgressReporter progress(partial ? "montecarlo shard " + o.shard : std::string("montecarlo"),
                              "runs", ProgressReporter::mode_for(o.quiet, o.progress));
    settings.progress = progress.callback();
    rows = run_montecarlo(s, settings);
    progress.finish();
  } catch (const std::invalid_argument& e) {
    std::cerr << "hyservo montecarlo: " << failure_text(e) << "\n";
    return kExitBadInput;
  } catch (const ScenarioError& e) {
    std::cerr << "hyservo montecarlo: --controller: " << failure_text(e) << "\n";
    return kExitBadInput;
  }
  const double wall =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (!o.quiet) {
    std::printf("%zu samples x %zu controllers = %zu runs in %.2f s (%.0f runs/s)\n",
                rows.draws.size(), rows.header.at("controllers").size(), rows.runs.size(), wall,
                static_cast<double>(rows.runs.size()) / wall);
  }
  if (partial) return write_shard(o, *folder, rows, partial_name, settings.shard.count);
  return write_study("montecarlo", *folder, rows, o.quiet);
}

int merge_command(const MergeOptions& o) {
  std::vector<MonteCarloRows> parts;
  for (const std::string& p : o.partials) {
    try {
      parts.push_back(read_partial_file(p));  // streamed: the partial's text never held whole
      if (parts.size() == 1) check_merge_fits(parts.front());  // before the rest are read
    } catch (const json::parse_error& e) {
      std::cerr << "hyservo merge: " << p << ": not JSON: " << failure_text(e) << "\n";
      return kExitBadInput;
    } catch (const std::invalid_argument& e) {
      std::cerr << "hyservo merge: " << failure_text(e) << "\n";
      return kExitBadInput;
    }
  }
  MonteCarloRows rows;
  try {
    rows = merge_partials(std::move(parts), o.partials);
  } catch (const std::invalid_argument& e) {
    std::cerr << "hyservo " << failure_text(e) << "\n";
    return kExitBadInput;
  }
  // Every draw re-derived from the study's scenario (given, or the path the shards ran).
  const std::string scenario =
      o.scenario.empty() ? rows.header.at("source").get<std::string>() : o.scenario;
  try {
    verify_draws(rows, load_scenario(scenario), scenario);
  } catch (const ScenarioError& e) {
    std::cerr << "hyservo merge: cannot re-derive the draws to check them: " << e.what()
              << "; give the study's scenario with --scenario FILE\n";
    return kExitBadInput;
  } catch (const std::invalid_argument& e) {
    std::cerr << "hyservo " << failure_text(e) << "\n";
    return kExitBadInput;
  }
  const fs::path dir =
      o.out.empty()
          ? fs::path("results") / ("montecarlo-" + rows.header.at("scenario").get<std::string>())
          : fs::path(o.out);
  std::unique_ptr<ResultsFolder> folder =
      open_output("merge", dir, o.force, {"montecarlo.json", "samples.csv"});
  if (!folder) return kExitBadInput;
  return write_study("merge", *folder, rows, o.quiet);
}

CLI::App* add_montecarlo_command(CLI::App& app, MonteCarloOptions& mc) {
  CLI::App* m = app.add_subcommand(
      "montecarlo",
      "Monte Carlo over the scenario's [uncertainty]: every controller on every sample; write "
      "DIR/montecarlo.json (distributions) and DIR/samples.csv");
  m->add_option("scenario", mc.scenario, "Scenario TOML file with an [uncertainty] table")
      ->required();
  m->add_option("--samples", mc.samples, "Samples N (default: [uncertainty] samples)")
      ->check(CLI::Range(1L, 100000000L));
  m->add_option("--seed", mc.seed, "Seed (default: [uncertainty] seed)")
      ->check(CLI::NonNegativeNumber);
  m->add_option("--controller", mc.controllers,
                "Comma-separated controllers (default: all); " + controllers_help());
  m->add_option("--shard", mc.shard,
                "I/N: run only shard I of N and write DIR/partial-I-of-N.json (combine with "
                "hyservo merge)");
  m->add_option("--threads", mc.threads, "Threads (default 0: all cores)")
      ->check(CLI::Range(0, 1024));
  m->add_option("--out", mc.out, "Output folder (default results/montecarlo-<scenario>)");
  m->add_flag("--force", mc.force, "Replace earlier results in the output folder");
  m->add_flag("--quiet", mc.quiet, "Print nothing on success (no progress either)");
  m->add_flag("--strict", mc.strict, "Refuse a scenario with plausibility warnings");
  m->add_flag("--progress", mc.progress,
              "Show the progress line even when stderr is not a terminal (otherwise one line at "
              "the end)");
  return m;
}

CLI::App* add_merge_command(CLI::App& app, MergeOptions& mo) {
  CLI::App* g = app.add_subcommand(
      "merge", "Combine the partial results of montecarlo --shard into the whole study's files");
  g->add_option("partials", mo.partials, "partial-I-of-N.json files, one per shard")->required();
  g->add_option("--scenario", mo.scenario,
                "The study's scenario, to re-derive and check every draw (default: the path "
                "the shards were run with)");
  g->add_option("--out", mo.out, "Output folder (default results/montecarlo-<scenario>)");
  g->add_flag("--force", mo.force, "Replace earlier results in the output folder");
  g->add_flag("--quiet", mo.quiet, "Print nothing on success (errors still go to stderr)");
  return g;
}

CLI::App* add_tune_command(CLI::App& app, TuneOptions& to) {
  CLI::App* t = app.add_subcommand(
      "tune",
      "Search a controller's gains (NLopt COBYLA) for the least tracking error subject to "
      "|u_cmd| <= u_sat, no chattering and (SRISE) Lambda (20) positive definite");
  t->add_option("scenario", to.scenario, "Scenario TOML file")->required();
  t->add_option("--controller", to.controller, "The controller to tune; " + controllers_help())
      ->required();
  t->add_option("--objective", to.objective,
                "max: max over the set of max|z1| (default); rms: mean of rms z1")
      ->check(CLI::IsMember({"max", "rms"}));
  t->add_option("--samples", to.samples,
                "Monte Carlo samples of [uncertainty] in the tuning set besides the scenario's "
                "plant (default 0)")
      ->check(CLI::Range(0L, 100000L));
  t->add_option("--seed", to.seed, "Seed of the tuning samples (default 1001)")
      ->check(CLI::NonNegativeNumber);
  t->add_option("--max-evals", to.max_evaluations, "Evaluation budget (default 300)")
      ->check(CLI::Range(1, 100000));
  t->add_option("--max-variation", to.max_variation_per_u_sat,
                "Chattering bound: total variation of u_cmd per second <= this x u_sat "
                "(default 20, i.e. 16 V/s for u_sat = 0.8 V)")
      ->check(CLI::PositiveNumber);
  t->add_flag("--lambda-report-only", to.lambda_report_only,
              "SRISE: report lambda_min(Lambda) instead of requiring it positive");
  t->add_flag("--allow-saturation", to.allow_saturation,
              "Drop the constraint |u_cmd| <= u_sat (the valve clips the command); SRISE's (13) "
              "stays");
  t->add_option("--min-phase-margin-deg", to.min_phase_margin_deg,
                "Constrain the phase margin of the linearised loop on every tuning plant [deg]");
  t->add_option("--min-gain-margin-dB", to.min_gain_margin_dB,
                "Constrain its gain margin [dB] (a loop whose phase never crosses -180 deg has "
                "none to violate)");
  t->add_option("--max-sensitivity", to.max_peak_sensitivity,
                "Constrain its peak sensitivity max |S| (e.g. 2)")
      ->check(CLI::PositiveNumber);
  t->add_option("--threads", to.threads, "Threads (default 0: all cores)")
      ->check(CLI::Range(0, 1024));
  t->add_option("--out", to.out, "Output folder (default results/tune-<scenario>-<controller>)");
  t->add_flag("--force", to.force, "Replace earlier results in the output folder");
  t->add_flag("--quiet", to.quiet, "No progress on stderr");
  t->add_flag("--strict", to.strict, "Refuse a scenario with plausibility warnings");
  t->add_flag("--progress", to.progress,
              "Show the progress line even when stderr is not a terminal (otherwise one line at "
              "the end)");
  return t;
}

}  // namespace hyservo::cli
