// hyservo benchmark: a suite of studies run into one folder with its scorecard
// (studies/benchmark.hpp).
#include <filesystem>
#include <iostream>
#include <string>

#include "hyservo/hyservo.hpp"
#include "signals.hpp"
#include "study_commands.hpp"

namespace hyservo::cli {

namespace fs = std::filesystem;

CLI::App* add_benchmark_command(CLI::App& app, BenchmarkOptions& o) {
  CLI::App* c = app.add_subcommand(
      "benchmark",
      "Run a benchmark suite (its runs, Monte Carlo studies and tunings, every controller alike) "
      "into DIR/steps/ and write DIR/scorecard.md and scorecard.json; started again on the same "
      "folder, it goes on from the last finished step");
  c->add_option("suite", o.suite, "Suite TOML file (docs/benchmark.md)")->required();
  c->add_option(
      "--controller", o.controllers,
      "Comma-separated controllers to add to every step (a plugin's, say); " + controllers_help());
  c->add_option("--out", o.out, "Output folder (default results/benchmark-<suite name>)");
  c->add_option("--threads", o.threads, "Threads of the studies (default 0: every core)");
  c->add_flag("--force", o.force,
              "Redo the steps whose inputs changed (the suite, a scenario, the controllers, "
              "hyservo) instead of refusing the folder; the others are kept");
  c->add_flag("--quiet", o.quiet, "Print no step lines and no scorecard");
  return c;
}

int benchmark_command(const BenchmarkOptions& o) {
  BenchmarkSuite suite;
  BenchmarkSettings settings;
  try {
    suite = load_benchmark_suite(o.suite);
    settings.extra_controllers = split_list(o.controllers);
    for (const std::string& c : benchmark_controllers(suite, settings)) (void)controller_spec(c);
  } catch (const std::exception& e) {
    std::cerr << "hyservo benchmark: " << failure_text(e) << "\n";
    return kExitBadInput;
  }
  settings.threads = o.threads;
  settings.redo_changed = o.force;
  if (!o.quiet) settings.log = [](const std::string& line) { std::cerr << line << "\n"; };
  const fs::path dir =
      o.out.empty() ? fs::path("results") / ("benchmark-" + suite.name) : fs::path(o.out);
  BenchmarkOutcome outcome;
  try {
    outcome = run_benchmark(suite, settings, dir);
  } catch (const std::exception& e) {
    if (stop_signal()) return interrupted_exit("benchmark");
    std::cerr << "hyservo benchmark: " << failure_text(e) << "\n";
    return kExitBadInput;
  }
  if (outcome.interrupted || stop_signal()) {
    std::cerr << "hyservo benchmark: stopped; the finished steps are kept in " << dir.string()
              << "/steps/, and the same command goes on from there\n";
    return interrupted_exit("benchmark");
  }
  if (!o.quiet) std::cout << scorecard_markdown(outcome.scorecard);
  std::cout << "wrote " << (dir / "scorecard.md").string() << " and scorecard.json ("
            << "steps: " << outcome.ran.size() << " run, " << outcome.kept.size() << " kept)\n";
  return kExitOk;
}

}  // namespace hyservo::cli
