// hyservo batch: every combination of a parameter grid, each controller on each, into one CSV.
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "hyservo/io/output.hpp"
#include "hyservo/io/results_folder.hpp"
#include "hyservo/scenario/scenario.hpp"
#include "hyservo/studies/batch.hpp"
#include "progress_reporter.hpp"
#include "signals.hpp"
#include "study_commands.hpp"

namespace fs = std::filesystem;

namespace hyservo::cli {

namespace {

// The scenario variants of o's grid: its axes, their combinations and each one's scenario,
// plausible (false, after the message, for bad input).
bool batch_scenarios(const BatchOptions& o, std::vector<hyservo::GridAxis>& axes,
                     std::vector<std::vector<hyservo::ScenarioOverride>>& variants,
                     std::vector<hyservo::Scenario>& scenarios) {
  std::string text, source;
  if (o.scenario.empty()) {
    text = std::string(hyservo::default_scenario_text());
    source = "<built-in consistent-case1>";
  } else {
    std::string why;
    if (!hyservo::read_input_file(o.scenario, text, why)) {
      std::cerr << "hyservo batch: " << o.scenario << ": " << why << "\n";
      return false;
    }
    source = o.scenario;
  }
  try {
    for (const auto& g : o.grids) axes.push_back(hyservo::parse_grid_axis(g));
    hyservo::check_grid(axes);
  } catch (const std::invalid_argument& e) {
    std::cerr << "hyservo batch: --grid " << failure_text(e) << "\n";
    return false;
  }
  variants = hyservo::grid_variants(axes);
  scenarios.reserve(variants.size());
  for (std::size_t v = 0; v < variants.size(); ++v) {
    try {
      scenarios.push_back(hyservo::parse_scenario(text, source, variants[v]));
    } catch (const hyservo::ScenarioError& e) {
      std::cerr << "hyservo batch: variant " << v << ": " << failure_text(e) << "\n";
      return false;
    }
  }
  bool plausible = true;
  for (std::size_t v = 0; v < scenarios.size(); ++v) {
    plausible &= hyservo::cli::report_plausibility("batch", scenarios[v], o.strict,
                                                   "variant " + std::to_string(v) + ": ");
  }
  return plausible;
}

// The batch's CSV file, or nullopt (after the message) for a folder: a batch writes one file.
std::optional<fs::path> batch_file(const BatchOptions& o, const std::string& scenario_name) {
  const fs::path out =
      o.out.empty() ? fs::path("results") / ("batch-" + scenario_name + ".csv") : fs::path(o.out);
  // A folder (an existing one, or a path ending in '/') is refused before anything is made there.
  std::error_code ec;
  if (out.filename().empty() || out.filename() == "." || out.filename() == ".." ||
      fs::is_directory(out, ec)) {
    std::cerr << "hyservo batch: --out " << out.string()
              << ": is a folder; a batch writes one CSV file (for example "
              << (out / "batch.csv").lexically_normal().string() << ")\n";
    return std::nullopt;
  }
  // An existing file is replaced (with --force) only if it is a batch table, whose header starts
  // with the variant column: a user's own CSV of that name is never written over.
  if (fs::exists(fs::symlink_status(out, ec))) {
    std::ifstream in(out, std::ios::binary);
    std::string start(8, '\0');
    in.read(start.data(), static_cast<std::streamsize>(start.size()));
    if (!in || start != "variant,") {
      std::cerr << "hyservo batch: --out " << out.string()
                << ": exists and is not a table hyservo batch wrote: not replaced, even with "
                   "--force (remove it or name another)\n";
      return std::nullopt;
    }
  }
  return out;
}

}  // namespace

CLI::App* add_batch_command(CLI::App& app, BatchOptions& o) {
  CLI::App* batch = app.add_subcommand(
      "batch",
      "Run a grid of scenario variants on all cores; write one CSV row of metrics per run");
  batch->add_option("scenario", o.scenario, "Scenario TOML file (default: the built-in one)");
  batch->add_option("--grid", o.grids,
                    "KEY=V1,V2,... or KEY=START:STOP:COUNT, KEY a dotted scenario key (e.g. "
                    "plant.mass_kg, controllers.srise.kr1); repeat for a product grid");
  batch->add_option("--controller", o.controllers,
                    "Comma-separated controllers (default: all); " + controllers_help());
  batch->add_option("--threads", o.threads, "Threads (default 0: all cores)")
      ->check(CLI::Range(0, 1024));
  batch->add_option("--out", o.out, "Output CSV (default results/batch-<scenario>.csv)");
  batch->add_flag("--force", o.force, "Replace an existing --out file");
  batch->add_flag("--quiet", o.quiet, "No progress on stderr");
  batch->add_flag("--strict", o.strict, "Refuse variants with plausibility warnings");
  batch->add_flag("--progress", o.progress,
                  "Show the progress line even when stderr is not a terminal (otherwise one line "
                  "at the end)");

  return batch;
}

int batch_command(const BatchOptions& o) {
  std::vector<hyservo::GridAxis> axes;
  std::vector<std::vector<hyservo::ScenarioOverride>> variants;
  std::vector<hyservo::Scenario> scenarios;
  if (!batch_scenarios(o, axes, variants, scenarios)) return kExitBadInput;
  const std::vector<std::string> names =
      o.controllers.empty() ? scenarios.front().controllers : split_list(o.controllers);
  for (const auto& n : names) {
    try {
      (void)hyservo::make_controller(scenarios.front(), n);
    } catch (const std::exception& e) {
      std::cerr << "hyservo batch: --controller " << n << ": " << failure_text(e) << "\n";
      return kExitBadInput;
    }
  }
  const std::optional<fs::path> out = batch_file(o, scenarios.front().name);
  if (!out) return kExitBadInput;
  // The file's own lock, staging and manifest beside it (results_folder.hpp): a second batch
  // writing the same file is refused, an existing file is kept without --force.
  const std::string file = out->filename().string();
  const std::unique_ptr<hyservo::ResultsFolder> folder =
      open_output("batch", out->parent_path().empty() ? fs::path(".") : out->parent_path(), o.force,
                  {file}, "-batch-" + file);
  if (!folder) return kExitBadInput;
  const auto start = std::chrono::steady_clock::now();
  ProgressReporter progress("batch", "runs", ProgressReporter::mode_for(o.quiet, o.progress));
  const std::vector<hyservo::BatchRun> runs = hyservo::run_batch(
      scenarios, names, o.threads, hyservo::kPrecomputeBudgetBytes, progress.callback());
  progress.finish();
  const double wall =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (stop_signal()) return interrupted_exit("batch");

  int failed = 0;
  for (const auto& r : runs) failed += r.completed ? 0 : 1;
  try {
    hyservo::write_file_atomically(folder->staging() / file,
                                   hyservo::batch_csv(axes, variants, runs));
  } catch (const std::exception& e) {
    std::cerr << "hyservo batch: " << failure_text(e) << "\n";
    return kExitRunFailed;
  }
  if (const int code = commit_output("batch", *folder); code != kExitOk) return code;
  std::printf(
      "%zu variants x %zu controllers = %zu runs in %.3f s (%.1f runs/s); %d failed; "
      "wrote %s\n",
      variants.size(), names.size(), runs.size(), wall, static_cast<double>(runs.size()) / wall,
      failed, out->string().c_str());
  return failed ? kExitRunFailed : kExitOk;
}

}  // namespace hyservo::cli
