// hyservo: a thin command-line front end over the library.
//
// Exit codes: 0 success, 2 bad usage or bad input, 1 a run that failed, 128 + N stopped by
// signal N (130 SIGINT, 143 SIGTERM; nothing written).
#include <CLI/CLI.hpp>
#include <functional>
#include <iostream>
#include <memory>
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

struct CheckOptions {
  std::string path;
  bool json = false, no_identity = false, strict = false;
};

int check_command(const CheckOptions& o) {
  hyservo::Scenario scenario;
  try {
    scenario = o.path.empty() ? hyservo::default_scenario() : hyservo::load_scenario(o.path);
  } catch (const hyservo::ScenarioError& e) {
    std::cerr << "hyservo check: " << hyservo::cli::failure_text(e) << "\n";
    return kExitBadInput;
  }
  if (!hyservo::cli::report_plausibility("check", scenario, o.strict)) return kExitBadInput;
  hyservo::TheoryReport r;
  try {
    r = hyservo::check_theory(scenario, !o.no_identity);
  } catch (const std::invalid_argument& e) {  // a scenario the checks do not apply to
    std::cerr << "hyservo check: " << (o.path.empty() ? "the built-in scenario" : o.path) << ": "
              << hyservo::cli::failure_text(e) << "\n";
    return kExitBadInput;
  }
  // Stopped part way, the checks' numbers are not the scenario's: none are printed.
  if (hyservo::cli::stop_signal()) return hyservo::cli::interrupted_exit("check");
  if (o.json) {
    std::cout << hyservo::theory_json(r).dump(2) << "\n";
  } else {
    std::cout << hyservo::theory_text(r);
  }
  return kExitOk;
}

CLI::App* add_check_command(CLI::App& app, CheckOptions& o) {
  CLI::App* check = app.add_subcommand(
      "check",
      "The paper's conditions for a scenario: (13), Lambda (20), beta (17), identity (22)");
  check->add_option("scenario", o.path, "Scenario TOML file (default: the built-in one)");
  check->add_flag("--json", o.json, "Print JSON");
  check->add_flag("--no-identity", o.no_identity, "Skip the (slower) identity check (22)");
  check->add_flag("--strict", o.strict, "Refuse a scenario with plausibility warnings");
  return check;
}

struct TableOptions {
  std::vector<std::string> paths;
};

CLI::App* add_table_command(CLI::App& app, TableOptions& o) {
  CLI::App* table = app.add_subcommand(
      "table", "Print the metrics table of finished runs (summary.json files or their folders)");
  table->add_option("summaries", o.paths, "summary.json files or folders holding one")->required();
  return table;
}

struct StatsOptions {
  std::string dir, signal = "z1_m";
  double from = 0.0, to = 1e300;
};

CLI::App* add_stats_command(CLI::App& app, StatsOptions& o) {
  CLI::App* stats = app.add_subcommand(
      "stats", "max |signal| over a time window, for every CSV of a results folder");
  stats->add_option("results", o.dir, "Folder holding the CSV files of a run")->required();
  stats->add_option("--signal", o.signal, "Column name (default z1_m)");
  stats->add_option("--from", o.from, "Window start [s] (default 0)");
  stats->add_option("--to", o.to, "Window end, excluded [s] (default: the end)");
  return stats;
}

struct PlotOptions {
  std::vector<std::string> dirs;
  std::string compare;
};

CLI::App* add_plot_command(CLI::App& app, PlotOptions& o) {
  CLI::App* plot = app.add_subcommand(
      "plot",
      "Render the figures of finished runs or Monte Carlo studies from their files (into "
      "DIR/figures/)");
  plot->add_option("results", o.dirs,
                   "Results folders (summary.json and CSVs, or montecarlo.json and samples.csv)")
      ->required();
  plot->add_option("--compare", o.compare,
                   "Also draw one figure comparing the Monte Carlo studies: STEM.png and STEM.svg");
  return plot;
}

int plot_command(const PlotOptions& o) {
  std::vector<std::string> args;
  if (!o.compare.empty()) args = {"--compare", o.compare};
  args.insert(args.end(), o.dirs.begin(), o.dirs.end());
  return hyservo::cli::report_tool("plot", args);
}

struct ReportOptions {
  std::string root = "results", out;
};

CLI::App* add_report_command(CLI::App& app, ReportOptions& o) {
  CLI::App* report = app.add_subcommand(
      "report", "Write one self-contained HTML page for every results folder under ROOT");
  report->add_option("root", o.root,
                     "Folder holding one folder per scenario run (default results)");
  report->add_option("--out", o.out, "Output file (default ROOT/report.html)");
  return report;
}

int report_command(const ReportOptions& o) {
  std::vector<std::string> args = {o.root};
  if (!o.out.empty()) args.push_back(o.out);
  return hyservo::cli::report_tool("report", args);
}

// A command: its subcommand, whose options are bound to what `run` reads.
struct Command {
  CLI::App* sub;
  std::function<int()> run;
};

// A command whose options are an Options: `add` declares them on a new subcommand of `app`,
// `run` runs it.
template <class Options, class Run>
Command command(CLI::App& app, CLI::App* (*add)(CLI::App&, Options&), Run run) {
  auto options = std::make_shared<Options>();
  return {add(app, *options), [options, run] { return run(*options); }};
}

// A command without options that prints `text()`.
Command printing(CLI::App* sub, std::function<std::string()> text) {
  return {sub, [text = std::move(text)] {
            std::cout << text();
            return kExitOk;
          }};
}

Command list_command_of(CLI::App& app, bool plants) {
  auto as_json = std::make_shared<bool>(false);
  CLI::App* sub = plants ? app.add_subcommand("plants",
                                              "List the registered plant models with every "
                                              "parameter's unit, range and default")
                         : app.add_subcommand("controllers",
                                              "List the registered controllers with every "
                                              "gain's unit, range and default");
  sub->add_flag("--json", *as_json, "Print JSON");
  return {sub, [as_json, plants] { return hyservo::cli::list_command(plants, *as_json); }};
}

std::string key_tables() {
  std::string text;
  for (const auto& [section, markdown] : hyservo::scenario_key_tables()) {
    text.append("[").append(section).append("]\n").append(markdown).append("\n");
  }
  return text;
}

Command completion_command_of(CLI::App& app) {
  auto shell = std::make_shared<std::string>();
  CLI::App* sub = app.add_subcommand(
      "completion", "Print the bash or zsh completion script (source it, or install it)");
  sub->add_option("shell", *shell, "bash or zsh")
      ->required()
      ->check(CLI::IsMember({"bash", "zsh"}));
  return printing(sub, [&app, shell] {
    return *shell == "bash" ? hyservo::cli::bash_completion(app)
                            : hyservo::cli::zsh_completion(app);
  });
}

// Every command, in the order of the help's list.
std::vector<Command> add_commands(CLI::App& app) {
  namespace cli = hyservo::cli;
  return {
      command(app, &cli::add_run_command, &cli::run_command),
      command(app, &add_table_command,
              [](const TableOptions& o) { return cli::table_command(o.paths); }),
      command(
          app, &add_stats_command,
          [](const StatsOptions& o) { return cli::stats_command(o.dir, o.signal, o.from, o.to); }),
      command(app, &add_check_command, &check_command),
      command(app, &cli::add_batch_command, &cli::batch_command),
      command(app, &add_plot_command, &plot_command),
      command(app, &add_report_command, &report_command),
      command(app, &cli::add_montecarlo_command, &cli::montecarlo_command),
      command(app, &cli::add_merge_command, &cli::merge_command),
      command(app, &cli::add_tune_command, &cli::tune_command),
      command(app, &cli::add_freqresp_command, &cli::freqresp_command),
      command(app, &cli::add_excite_command, &cli::excite_command),
      command(app, &cli::add_identify_command, &cli::identify_command),
      command(app, &cli::add_benchmark_command, &cli::benchmark_command),
      command(app, &cli::add_export_fmu_command, &cli::export_fmu_command),
      printing(app.add_subcommand("default-scenario", "Print the built-in default scenario (TOML)"),
               [] { return std::string(hyservo::default_scenario_text()); }),
      list_command_of(app, false),
      list_command_of(app, true),
      printing(app.add_subcommand("keys",
                                  "Print the key tables of scenario files (Markdown: key, "
                                  "unit, range, default, doc)"),
               &key_tables),
      completion_command_of(app),
      printing(app.add_subcommand("manpage", "Print the man page (roff; man -l reads it)"),
               [&app] { return hyservo::cli::man_page(app); }),
  };
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "hyservo: simulate and control valve-controlled electro-hydraulic servo systems "
      "(SRISE and RISE of Bai et al.)",
      "hyservo"};
  app.set_version_flag("--version", std::string("hyservo ") + hyservo::kVersion);
  app.require_subcommand(1);
  const std::vector<Command> commands = add_commands(app);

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
  for (const Command& c : commands) {
    if (!*c.sub) continue;
    try {
      const int code = c.run();
      // A command that ended in failure after a stop signal (an input it was waiting on, say)
      // was stopped: 130 / 143, whatever its own code.
      const int sig = hyservo::cli::stop_signal();
      return sig != 0 && code != kExitOk ? 128 + sig : code;
    } catch (const std::exception& e) {
      std::cerr << "hyservo " << c.sub->get_name() << ": " << hyservo::cli::failure_text(e) << "\n";
      return kExitRunFailed;
    }
  }
  return kExitBadInput;
}
