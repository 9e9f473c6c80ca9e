// The benchmark: the studies declared once as the steps of a suite file, every controller put
// through every step alike, and one scorecard of the headline numbers (docs/benchmark.md).
//
// A suite (TOML) names its controllers and its steps in order. A step is a run of a scenario, a
// batch over a grid of its keys, a Monte Carlo study, the loop's frequency response, or a tuning of
// every controller in turn with the same objective, budget and constraints (its tuned scenario is
// what a later step names as "tuned:STEP"). A step's scores name a number in each controller's
// entry of the step's results, by its dotted path there (summary.json's controllers.<c> for a run;
// for a batch, `variants.I` and `worst` (each metric's largest over the variants that completed)
// and `stopped_variants`; montecarlo.json's controllers.<c> for a study; tune.json for a tuning;
// freqresp.json's controllers.<c> for the loop's frequency response, `measured.phase_margin_deg`
// say). A suite is run into a folder, a step into DIR/steps/<name>/, whose result.json is written
// last and carries a digest of the step's inputs: a suite started again skips the steps whose
// result.json matches, redoes an interrupted one, and refuses a folder made from other inputs.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace hyservo {

enum class BenchmarkStepKind { run, batch, montecarlo, tune, freqresp };

/// A headline number: `value` is a dotted path inside each controller's entry of the step's
/// results; the scorecard shows it times `scale`, in `unit`.
struct BenchmarkScore {
  std::string name;
  std::string value;
  double scale = 1.0;
  std::string unit;
  bool lower_is_better = true;
  std::string doc;
};

struct BenchmarkStep {
  std::string name;
  BenchmarkStepKind kind = BenchmarkStepKind::run;
  /// a scenario file (relative to the suite's folder) or "tuned:STEP"
  std::string scenario;
  std::vector<std::string> set;  ///< overrides "key=value", as `--set`
  std::vector<std::string>
      grid;  ///< batch: axes "KEY=V1,V2" or "KEY=START:STOP:COUNT", as `--grid`
  /// the suite's controllers this step runs (empty: all of them); added controllers run always
  std::vector<std::string> controllers;
  /// run: write each controller's series, keeping every n-th period (0: no series)
  int series_every = 0;
  long samples = 0;  ///< montecarlo: N; tune: the tuning set's samples
  std::uint64_t seed = 1;
  std::string objective = "max";          ///< tune: "max" or "rms"
  int max_evaluations = 300;              ///< tune
  double max_variation_per_u_sat = 20.0;  ///< tune: the chattering bound V_max over u_sat
  bool lambda_report_only = false;
  bool allow_saturation = false;
  std::vector<BenchmarkScore> scores;
  /// The step as declared, for its digest.
  nlohmann::json declaration() const;
};

struct BenchmarkSuite {
  std::string name;
  std::string description;
  std::string source;            ///< the file's path as given
  std::filesystem::path folder;  ///< where its scenario files are looked up
  std::vector<std::string> controllers;
  std::vector<BenchmarkStep> steps;
};

/// Reads a suite; a bad key, value or reference is a ScenarioError naming the file, the line,
/// the key and what was expected. Controllers are checked against the registry when run.
BenchmarkSuite parse_benchmark_suite(const std::string& text, const std::string& source,
                                     const std::filesystem::path& folder);
BenchmarkSuite load_benchmark_suite(const std::filesystem::path& path);

struct BenchmarkSettings {
  /// controllers added to the suite's in every step (a plugin's, say)
  std::vector<std::string> extra_controllers;
  int threads = 0;  ///< 0: every core
  /// --force: a step made from other inputs is redone (its files replaced) instead of refused
  bool redo_changed = false;
  /// a line for each step as it starts or is kept
  std::function<void(const std::string&)> log = {};
};

struct BenchmarkOutcome {
  bool interrupted = false;
  std::vector<std::string> ran, kept;  ///< steps run now, steps kept from before
  nlohmann::json scorecard;            ///< scorecard.json (null when interrupted)
};

/// Runs the suite into `dir` (created; or a benchmark folder of an earlier start of the same
/// suite, which it goes on from) and writes DIR/scorecard.json and DIR/scorecard.md. Stops after
/// the step during which a stop was requested (core/interrupt.hpp), without its result.json.
BenchmarkOutcome run_benchmark(const BenchmarkSuite& suite, const BenchmarkSettings& settings,
                               const std::filesystem::path& dir);

/// The controllers of a run: the suite's, then the extra ones not among them.
std::vector<std::string> benchmark_controllers(const BenchmarkSuite& suite,
                                               const BenchmarkSettings& settings);
/// The controllers of one step: its own list (or the suite's), then the extra ones.
std::vector<std::string> step_controllers(const BenchmarkStep& step,
                                          const BenchmarkSettings& settings);

/// The scorecard from the steps' results ({step name: result.json}); a missing number is null.
nlohmann::json benchmark_scorecard(const BenchmarkSuite& suite,
                                   const std::vector<std::string>& controllers,
                                   const nlohmann::json& results);
/// scorecard.md: one row per controller, one column per score, each cell linking to its step.
std::string scorecard_markdown(const nlohmann::json& scorecard);

}  // namespace hyservo
