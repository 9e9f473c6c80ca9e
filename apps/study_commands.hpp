// The CLI's study commands: montecarlo, merge (apps/study_commands.cpp) and tune
// (apps/tune_command.cpp).
#pragma once

#include <CLI/CLI.hpp>
#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "hyservo/io/results_folder.hpp"
#include "hyservo/scenario/scenario.hpp"
#include "hyservo/studies/frequency_response.hpp"

namespace hyservo::cli {

constexpr int kExitOk = 0;
constexpr int kExitRunFailed = 1;
constexpr int kExitBadInput = 2;

/// Prints the scenario's plausibility warnings (scenario/plausibility.hpp) on stderr as "hyservo
/// COMMAND: warning: WHERE KEY = VALUE: REASON"; with `strict` as errors, and returns false (the
/// command then exits kExitBadInput).
bool report_plausibility(const char* command, const Scenario& s, bool strict,
                         const std::string& where = "");

/// "a,b,,c" → {"a", "b", "c"}: a comma-separated option, empty items dropped.
std::vector<std::string> split_list(const std::string& s);

/// Opens the output folder for a new result (results_folder.hpp), printing "hyservo COMMAND:
/// --out ..." and returning null when it is refused (another writer, an earlier result without
/// --force, not writable). `set` names a shard's or a batch file's own output; `legacy` the
/// files that count as an earlier result in a folder without a manifest.
std::unique_ptr<ResultsFolder> open_output(const char* command, const std::filesystem::path& dir,
                                           bool force, std::vector<std::string> legacy,
                                           std::string set = "");
/// Moves the staged result into place: kExitOk. When a stop signal came while the files were
/// written, nothing is moved and the interrupted exit (130 / 143, after its message) is returned;
/// when the move fails, kExitRunFailed after the message.
int commit_output(const char* command, ResultsFolder& folder);

struct RunOptions {
  std::string scenario;
  std::string controllers;
  std::string out;
  int every = 0;  ///< 0: default_record_every (io/run.hpp)
  bool quiet = false;
  bool no_series = false;
  std::string format = "csv";
  bool force = false;
  std::optional<std::uint64_t> sample;  ///< replay this Monte Carlo sample
  std::optional<std::uint64_t> seed;    ///< its seed (default: [uncertainty] seed)
  std::vector<std::string> set;         ///< KEY=VALUE overrides
  bool strict = false;                  ///< plausibility warnings are errors
};
/// `hyservo run` (apps/run_command.cpp); its subcommand, options bound to o.
int run_command(const RunOptions& o);
CLI::App* add_run_command(CLI::App& app, RunOptions& o);

struct MonteCarloOptions {
  std::string scenario;
  std::optional<long> samples;
  std::optional<std::uint64_t> seed;
  std::string controllers;
  std::string shard;
  int threads = 0;
  std::string out;
  bool force = false;
  bool quiet = false;
  bool progress = false;  ///< progress line even when stderr is not a terminal
  bool strict = false;    ///< plausibility warnings are errors
};
int montecarlo_command(const MonteCarloOptions& o);
CLI::App* add_montecarlo_command(CLI::App& app, MonteCarloOptions& o);

struct MergeOptions {
  std::vector<std::string> partials;
  std::string scenario;  ///< to re-derive the draws (default: the study's source path)
  std::string out;
  bool force = false;
  bool quiet = false;  ///< print nothing on success (errors still go to stderr)
};
int merge_command(const MergeOptions& o);
CLI::App* add_merge_command(CLI::App& app, MergeOptions& o);

struct TuneOptions {
  std::string scenario;
  std::string controller;
  std::string objective = "max";
  long samples = 0;  ///< Monte Carlo samples to tune on besides the nominal plant
  std::uint64_t seed = 1001;
  int max_evaluations = 300;
  double max_variation_per_u_sat = 20.0;
  bool lambda_report_only = false;
  bool allow_saturation = false;
  std::optional<double> min_phase_margin_deg, min_gain_margin_dB, max_peak_sensitivity;
  int threads = 0;
  std::string out;
  bool force = false;
  bool quiet = false;     ///< no progress on stderr
  bool progress = false;  ///< progress line even when stderr is not a terminal
  bool strict = false;    ///< plausibility warnings are errors
};
int tune_command(const TuneOptions& o);
CLI::App* add_tune_command(CLI::App& app, TuneOptions& o);

/// `hyservo plot` and `hyservo report`: run tools/hyservo_report.py COMMAND ARGS.
int report_tool(const char* command, const std::vector<std::string>& args);
/// `hyservo table`: the metrics table of finished runs.
int table_command(const std::vector<std::string>& paths);
/// `hyservo stats`: max |signal| over [from, to) of every CSV of a results folder.
int stats_command(const std::string& dir, const std::string& signal, double from, double to);

/// "registered: srise, rise, pid; hyservo controllers lists them with their gains" for the
/// --controller help of every command (the registry's list, not a copy of it).
std::string controllers_help();

/// `hyservo controllers [--json]` (plants = false) and `hyservo plants [--json]`.
int list_command(bool plants, bool as_json);

struct BatchOptions {
  std::string scenario;
  std::vector<std::string> grids;
  std::string controllers;
  int threads = 0;
  std::string out;
  bool force = false;
  bool quiet = false;     ///< no progress on stderr
  bool progress = false;  ///< progress line even when stderr is not a terminal
  bool strict = false;    ///< plausibility warnings are errors
};
/// `hyservo batch`.
int batch_command(const BatchOptions& o);
CLI::App* add_batch_command(CLI::App& app, BatchOptions& o);

struct ExportFmuOptions {
  std::string scenario;
  std::string controller;
  bool plant = false;
  bool reference_inputs = false;
  std::string out;
};
CLI::App* add_export_fmu_command(CLI::App& app, ExportFmuOptions& o);
int export_fmu_command(const ExportFmuOptions& o);

struct FreqrespOptions {
  std::string scenario;
  std::string controllers;
  FrequencyResponseOptions options;
  std::optional<double> to_Hz;  ///< default: min(1000 Hz, 0.45 / T_s)
  bool no_refine = false;
  std::vector<std::string> set;
  std::string out;
  bool force = false;
  bool quiet = false;
};
/// `hyservo freqresp` (apps/freqresp_command.cpp).
CLI::App* add_freqresp_command(CLI::App& app, FreqrespOptions& o);
int freqresp_command(const FreqrespOptions& o);

struct ExciteOptions {
  std::string scenario;
  std::string out;
  bool respond = false;
  bool loaded = false;
  std::string closed_loop;  ///< the controller of a closed-loop experiment (empty: open loop)
  std::map<std::string, std::string> given;  ///< the excitation's fields as typed, by name
};
/// `hyservo excite` (apps/identify_command.cpp).
CLI::App* add_excite_command(CLI::App& app, ExciteOptions& o);
int excite_command(const ExciteOptions& o);

struct IdentifyCommandOptions {
  std::string log;
  std::string scenario;
  std::string model = "design";
  std::string fit;
  std::string out;
  bool force = false;
  bool quiet = false;
  std::map<std::string, std::string> given;  ///< the identification's fields as typed, by name
};
/// `hyservo identify` (apps/identify_command.cpp).
CLI::App* add_identify_command(CLI::App& app, IdentifyCommandOptions& o);
int identify_command(const IdentifyCommandOptions& o);

struct BenchmarkOptions {
  std::string suite;
  std::string controllers;  ///< added to the suite's
  std::string out;
  int threads = 0;
  bool force = false;
  bool quiet = false;
};
/// `hyservo benchmark` (apps/benchmark_command.cpp).
CLI::App* add_benchmark_command(CLI::App& app, BenchmarkOptions& o);
int benchmark_command(const BenchmarkOptions& o);

/// Generated from the CLI's own definition (apps/completion_command.cpp): each command's examples
/// as its --help footer, the bash and zsh completion scripts, the man page (roff).
void add_examples(CLI::App& app);
std::string bash_completion(const CLI::App& app);
std::string zsh_completion(const CLI::App& app);
std::string man_page(const CLI::App& app);

/// Bare `hyservo` and `hyservo help [COMMAND]` (the help, exit 0), or a first word that is no
/// command (exit 2, with the nearest); nullopt: go on and parse.
std::optional<int> help_or_unknown_command(CLI::App& app, int argc, char** argv);
/// The exit code of a failed parse, after its message: an option the command does not have is
/// named with the nearest it has.
int parse_failure(CLI::App& app, const CLI::ParseError& e);

}  // namespace hyservo::cli
