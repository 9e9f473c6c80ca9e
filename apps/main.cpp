// hyservo: a thin command-line front end over the library.
//
// Exit codes: 0 success, 2 bad usage or bad input, 1 a run that failed, 128 + N stopped by
// signal N (130 SIGINT, 143 SIGTERM; nothing written).
#include <CLI/CLI.hpp>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "hyservo/hyservo.hpp"
#include "signals.hpp"
#include "study_commands.hpp"

namespace {

using hyservo::cli::kExitBadInput;
using hyservo::cli::kExitOk;
using hyservo::cli::kExitRunFailed;

int check_command(const std::string& path, bool as_json, bool no_identity, bool strict) {
  hyservo::Scenario scenario;
  try {
    scenario = path.empty() ? hyservo::default_scenario() : hyservo::load_scenario(path);
  } catch (const hyservo::ScenarioError& e) {
    std::cerr << "hyservo check: " << hyservo::cli::failure_text(e) << "\n";
    return kExitBadInput;
  }
  if (!hyservo::cli::report_plausibility("check", scenario, strict)) return kExitBadInput;
  const hyservo::TheoryReport r = hyservo::check_theory(scenario, !no_identity);
  // Stopped part way, the checks' numbers are not the scenario's: none are printed.
  if (hyservo::cli::stop_signal()) return hyservo::cli::interrupted_exit("check");
  if (as_json) {
    std::cout << hyservo::theory_json(r).dump(2) << "\n";
  } else {
    std::cout << hyservo::theory_text(r);
  }
  return kExitOk;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "hyservo: simulate and control valve-controlled electro-hydraulic servo systems "
      "(SRISE and RISE of Bai et al.)",
      "hyservo"};
  app.set_version_flag("--version", std::string("hyservo ") + hyservo::kVersion);
  app.require_subcommand(1);

  hyservo::cli::RunOptions ro;
  CLI::App* run = app.add_subcommand(
      "run",
      "Run a scenario with its controllers; write DIR/<controller>.csv and DIR/summary.json");
  run->add_option("scenario", ro.scenario,
                  "Scenario TOML file (default: the built-in consistent Case 1)");
  run->add_option("--controller", ro.controllers,
                  "Comma-separated controllers to run (default: all the scenario defines); " +
                      hyservo::cli::controllers_help());
  run->add_option("--out", ro.out, "Output folder (default: results/<scenario name>)");
  run->add_option("--every", ro.every,
                  "Store every N-th controller period in the CSV (default: the smallest N that "
                  "keeps a run within " +
                      std::to_string(static_cast<long>(hyservo::kDefaultSeriesSteps) + 1) +
                      " rows; 1: every period)")
      ->check(CLI::Range(1, 1000000));
  run->add_flag("--quiet", ro.quiet, "Print no table");
  run->add_flag("--strict", ro.strict, "Refuse a scenario with plausibility warnings");
  run->add_flag("--force", ro.force,
                "Replace an earlier run in the output folder (otherwise such a folder is refused)");
  run->add_option("--format", ro.format,
                  "Time-series files: csv (streamed), mat (MATLAB, one N x 1 double per column and "
                  "the summary as a struct), or both")
      ->check(CLI::IsMember({"csv", "mat", "both"}));
  run->add_flag("--no-series", ro.no_series,
                "Store no time series and write no CSV (metrics and summary.json only)");
  run->add_option("--sample", ro.sample,
                  "Replay Monte Carlo sample K of the scenario's [uncertainty] exactly (as "
                  "hyservo montecarlo ran it)")
      ->check(CLI::NonNegativeNumber);
  run->add_option("--seed", ro.seed, "Seed of --sample (default: [uncertainty] seed)")
      ->check(CLI::NonNegativeNumber);
  run->add_option("--set", ro.set,
                  "KEY=VALUE: change one scenario value before it is checked (repeatable; keys "
                  "as in the file: simulation.initial.position_m=0.005)");

  std::vector<std::string> table_paths;
  CLI::App* table = app.add_subcommand(
      "table", "Print the metrics table of finished runs (summary.json files or their folders)");
  table->add_option("summaries", table_paths, "summary.json files or folders holding one")
      ->required();

  std::string stats_dir, stats_signal = "z1_m";
  double stats_from = 0.0, stats_to = 1e300;
  CLI::App* stats = app.add_subcommand(
      "stats", "max |signal| over a time window, for every CSV of a results folder");
  stats->add_option("results", stats_dir, "Folder holding the CSV files of a run")->required();
  stats->add_option("--signal", stats_signal, "Column name (default z1_m)");
  stats->add_option("--from", stats_from, "Window start [s] (default 0)");
  stats->add_option("--to", stats_to, "Window end, excluded [s] (default: the end)");

  std::string check_path;
  bool check_json = false, check_no_identity = false, check_strict = false;
  CLI::App* check = app.add_subcommand(
      "check",
      "The paper's conditions for a scenario: (13), Lambda (20), beta (17), identity (22)");
  check->add_option("scenario", check_path, "Scenario TOML file (default: the built-in one)");
  check->add_flag("--json", check_json, "Print JSON");
  check->add_flag("--no-identity", check_no_identity, "Skip the (slower) identity check (22)");
  check->add_flag("--strict", check_strict, "Refuse a scenario with plausibility warnings");

  hyservo::cli::BatchOptions bo;
  CLI::App* batch = app.add_subcommand(
      "batch",
      "Run a grid of scenario variants on all cores; write one CSV row of metrics per run");
  batch->add_option("scenario", bo.scenario, "Scenario TOML file (default: the built-in one)");
  batch->add_option("--grid", bo.grids,
                    "KEY=V1,V2,... or KEY=START:STOP:COUNT, KEY a dotted scenario key (e.g. "
                    "plant.mass_kg, controllers.srise.kr1); repeat for a product grid");
  batch->add_option(
      "--controller", bo.controllers,
      "Comma-separated controllers (default: all); " + hyservo::cli::controllers_help());
  batch->add_option("--threads", bo.threads, "Threads (default 0: all cores)")
      ->check(CLI::Range(0, 1024));
  batch->add_option("--out", bo.out, "Output CSV (default results/batch-<scenario>.csv)");
  batch->add_flag("--force", bo.force, "Replace an existing --out file");
  batch->add_flag("--quiet", bo.quiet, "No progress on stderr");
  batch->add_flag("--strict", bo.strict, "Refuse variants with plausibility warnings");
  batch->add_flag("--progress", bo.progress,
                  "Show the progress line even when stderr is not a terminal (otherwise one line "
                  "at the end)");

  std::vector<std::string> plot_dirs;
  std::string plot_compare;
  CLI::App* plot = app.add_subcommand(
      "plot",
      "Render the figures of finished runs or Monte Carlo studies from their files (into "
      "DIR/figures/)");
  plot->add_option("results", plot_dirs,
                   "Results folders (summary.json and CSVs, or montecarlo.json and samples.csv)")
      ->required();
  plot->add_option("--compare", plot_compare,
                   "Also draw one figure comparing the Monte Carlo studies: STEM.png and STEM.svg");

  std::string report_root = "results", report_out;
  CLI::App* report = app.add_subcommand(
      "report", "Write one self-contained HTML page for every results folder under ROOT");
  report->add_option("root", report_root,
                     "Folder holding one folder per scenario run (default results)");
  report->add_option("--out", report_out, "Output file (default ROOT/report.html)");

  hyservo::cli::MonteCarloOptions mco;
  hyservo::cli::MergeOptions mgo;
  hyservo::cli::TuneOptions tno;
  const auto study = hyservo::cli::add_study_commands(app, mco, mgo, tno);

  hyservo::cli::FreqrespOptions fro;
  CLI::App* freqresp = hyservo::cli::add_freqresp_command(app, fro);

  hyservo::cli::ExciteOptions exo;
  CLI::App* excite = hyservo::cli::add_excite_command(app, exo);
  hyservo::cli::IdentifyCommandOptions ido;
  CLI::App* identify = hyservo::cli::add_identify_command(app, ido);

  hyservo::cli::BenchmarkOptions bmo;
  CLI::App* benchmark = hyservo::cli::add_benchmark_command(app, bmo);

  hyservo::cli::ExportFmuOptions fmo;
  CLI::App* export_fmu = hyservo::cli::add_export_fmu_command(app, fmo);

  CLI::App* print_default =
      app.add_subcommand("default-scenario", "Print the built-in default scenario (TOML)");

  bool list_json = false;
  CLI::App* list_controllers = app.add_subcommand(
      "controllers", "List the registered controllers with every gain's unit, range and default");
  list_controllers->add_flag("--json", list_json, "Print JSON");
  CLI::App* list_plants = app.add_subcommand(
      "plants", "List the registered plant models with every parameter's unit, range and default");
  list_plants->add_flag("--json", list_json, "Print JSON");

  CLI::App* keys = app.add_subcommand(
      "keys", "Print the key tables of scenario files (Markdown: key, unit, range, default, doc)");

  std::string completion_shell;
  CLI::App* completion = app.add_subcommand(
      "completion", "Print the bash or zsh completion script (source it, or install it)");
  completion->add_option("shell", completion_shell, "bash or zsh")
      ->required()
      ->check(CLI::IsMember({"bash", "zsh"}));
  CLI::App* manpage = app.add_subcommand("manpage", "Print the man page (roff; man -l reads it)");

  // --plugin on every command.
  std::vector<std::string> plugins;
  for (CLI::App* sub : app.get_subcommands([](CLI::App*) { return true; })) {
    sub->add_option("--plugin", plugins,
                    "Load controllers or plant models from a shared library built against this "
                    "hyservo (repeatable; a scenario file never loads code)");
  }

  hyservo::cli::add_examples(app);
  if (const std::optional<int> code = hyservo::cli::help_or_unknown_command(app, argc, argv)) {
    return *code;
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return hyservo::cli::parse_failure(app, e);
  }
  for (const std::string& p : plugins) {
    try {
      hyservo::Registry::instance().load_plugin(p);
    } catch (const std::exception& e) {
      std::cerr << "hyservo: --plugin " << hyservo::cli::failure_text(e) << "\n";
      return kExitBadInput;
    }
  }
  hyservo::cli::install_stop_signals();
  try {
    if (*list_controllers) return hyservo::cli::list_command(false, list_json);
    if (*list_plants) return hyservo::cli::list_command(true, list_json);
    if (*keys) {
      for (const auto& [section, markdown] : hyservo::scenario_key_tables()) {
        std::cout << "[" << section << "]\n" << markdown << "\n";
      }
      return kExitOk;
    }
    if (*run) return hyservo::cli::run_command(ro);
    if (*batch) return hyservo::cli::batch_command(bo);
    if (*study[0]) return hyservo::cli::montecarlo_command(mco);
    if (*study[1]) return hyservo::cli::merge_command(mgo);
    if (*study[2]) return hyservo::cli::tune_command(tno);
    if (*plot) {
      std::vector<std::string> a;
      if (!plot_compare.empty()) a = {"--compare", plot_compare};
      a.insert(a.end(), plot_dirs.begin(), plot_dirs.end());
      return hyservo::cli::report_tool("plot", a);
    }
    if (*report) {
      std::vector<std::string> a = {report_root};
      if (!report_out.empty()) a.push_back(report_out);
      return hyservo::cli::report_tool("report", a);
    }
    if (*table) return hyservo::cli::table_command(table_paths);
    if (*export_fmu) return hyservo::cli::export_fmu_command(fmo);
    if (*freqresp) return hyservo::cli::freqresp_command(fro);
    if (*excite) return hyservo::cli::excite_command(exo);
    if (*identify) return hyservo::cli::identify_command(ido);
    if (*benchmark) return hyservo::cli::benchmark_command(bmo);
    if (*check) return check_command(check_path, check_json, check_no_identity, check_strict);
    if (*stats) return hyservo::cli::stats_command(stats_dir, stats_signal, stats_from, stats_to);
    if (*completion) {
      std::cout << (completion_shell == "bash" ? hyservo::cli::bash_completion(app)
                                               : hyservo::cli::zsh_completion(app));
      return kExitOk;
    }
    if (*manpage) {
      std::cout << hyservo::cli::man_page(app);
      return kExitOk;
    }
    if (*print_default) {
      std::cout << hyservo::default_scenario_text();
      return kExitOk;
    }
  } catch (const std::exception& e) {
    std::cerr << "hyservo: " << hyservo::cli::failure_text(e) << "\n";
    return kExitRunFailed;
  }
  return kExitBadInput;
}
