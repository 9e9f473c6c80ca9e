// Monte Carlo over the uncertainty set Ω_θ (Assumption 2): the true plant drawn from the
// scenario's [uncertainty] box, optionally a disturbance from its family and sensor noise from
// [sensors], every chosen controller run on every sample. The paper tests only a disturbance with
// exact parameters; this is the study its title promises.
//
// Reproducibility: sample k is a pure function of (scenario, seed, k). Its random numbers are
// the words of the Philox4x64-10 stream (seed, sample_draw) at counter k (random.hpp): first one
// uniform per uncertain parameter (in the order of the [plant] keys), low + (high − low) u with u
// the word's top 53 bits over 2⁵³, then one per disturbance interval given (amplitude,
// frequency, start), then the 64-bit seed of its sensor noise (whose period-k Gaussians are
// again a pure function of that seed and k). So the same seed gives the same samples whatever
// the thread count, shard or order, `hyservo run --sample K` replays sample K exactly, and the
// numbers are bit for bit the same with libstdc++ and libc++ (the generator and the Gaussian
// transform are ours; CI compares the two builds' samples.csv).
#pragma once

#include <cstdint>
#include <filesystem>
#include <istream>
#include <optional>
#include <ostream>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "hyservo/io/table_rows.hpp"
#include "hyservo/scenario/scenario.hpp"
#include "hyservo/studies/progress.hpp"

namespace hyservo {

/// What sample k drew.
struct SampleDraw {
  std::uint64_t index = 0;
  PlantParameters truth;  ///< the true plant of this sample
  Theta theta;            ///< θ of the true plant (Ω_θ is where these land)
  double amplitude_scale = 1.0;
  double frequency_scale = 1.0;
  double start_shift_s = 0.0;
  std::uint64_t noise_seed = 0;  ///< seed of the sensor noise (used when [sensors] is not ideal)
};

/// Throws ScenarioError when the scenario has no [uncertainty].
SampleDraw draw_sample(const Scenario& s, std::uint64_t seed, std::uint64_t index);
/// The scenario as sample `d` runs it: true plant, disturbance and noise seed replaced.
Scenario apply_draw(const Scenario& s, const SampleDraw& d);

/// Which samples a run computes: shard i of n (1-based) takes indices [⌊(i−1)N/n⌋, ⌊iN/n⌋).
struct Shard {
  long index = 1;
  long count = 1;
};
/// Parses "I/N" (1 <= I <= N). Throws std::invalid_argument with the text and the problem.
Shard parse_shard(const std::string& text);

struct MonteCarloSettings {
  std::uint64_t seed = 1;
  long samples = 100;                    ///< N of the whole study
  std::vector<std::string> controllers;  ///< empty: every controller of the scenario
  Shard shard;
  int threads = 0;  ///< 0: every core
  /// Shared input tables only within this; beyond, inputs evaluated in the loop (same results)
  std::size_t table_budget_bytes = kPrecomputeBudgetBytes;
  /// Samples advanced as one group by simulate_together() (the linear plant), each with every
  /// controller of the study: 8 x 3 runs for SRISE, RISE and PID (bench/README.md measures the
  /// group sizes). The results do not depend on it; a controller stepped for many runs in one
  /// call (a vectorised Python controller) wants larger groups. At least 1.
  std::size_t samples_together = 8;
  /// (runs done, runs of this shard) as samples finish (a group of samples reports once)
  ProgressFn progress = {};
  /// The shard's results are held in memory until they are written (montecarlo_results_bytes());
  /// a study whose results need more is refused before it starts. 0: half of
  /// usable_memory_bytes().
  std::size_t results_budget_bytes = 0;
};

/// One controller on one sample.
struct SampleRun {
  std::uint64_t sample = 0;
  std::string controller;
  Metrics metrics;
  bool completed = true;
  std::string failure;
};

/// The study's identity, written into every result so that partial results can be checked to
/// belong together: scenario name, source and digest, seed, N, controllers, u_sat, and the
/// uncertainty set and sensors as parsed.
using StudyHeader = nlohmann::json;

/// The raw results of a study or of a shard of it.
struct MonteCarloRows {
  StudyHeader header;
  Shard shard;
  std::vector<SampleDraw> draws;  ///< by sample index
  std::vector<SampleRun> runs;    ///< by (sample, controller order)
};

/// The memory a shard's results take until they are written: a SampleDraw a sample and a SampleRun
/// a sample and controller (their fixed sizes; a failure's text and a controller name longer than
/// 15 characters add to it).
std::size_t montecarlo_results_bytes(std::size_t samples, std::size_t controllers);
/// The memory this process may use: the least of the machine's RAM, the address-space limit
/// (ulimit -v) and the memory.max of its cgroup (a container's or a batch job's limit).
std::size_t usable_memory_bytes();
/// Throws std::invalid_argument when the results of `samples` samples x `controllers` need more
/// than `budget_bytes` (0: half of usable_memory_bytes()), saying how much and what to do:
/// run_montecarlo() and `hyservo merge` check it before they draw or read the rest.
void check_montecarlo_results_fit(std::size_t samples, std::size_t controllers,
                                  std::size_t budget_bytes = 0);
/// The same for the shard of `settings` of a study of `s` (run_montecarlo() checks it first; a
/// caller can before it creates anything).
void check_montecarlo_fits(const Scenario& s, const MonteCarloSettings& settings);
/// The same for the whole study a partial result belongs to (its header's samples and
/// controllers): what merging its shards holds.
void check_merge_fits(const MonteCarloRows& part);

/// Runs the shard's samples on `threads` threads. Controllers not defined by the scenario are
/// rejected (ScenarioError) before anything runs.
MonteCarloRows run_montecarlo(const Scenario& s, const MonteCarloSettings& settings);

/// Distribution of one metric over the completed samples of one controller. Percentiles by
/// linear interpolation between order statistics (numpy's default); std is the sample standard
/// deviation (n − 1).
struct MetricDistribution {
  std::string metric;
  std::size_t count = 0;
  double mean = 0, std = 0, min = 0, p05 = 0, p50 = 0, p95 = 0, max = 0;
  std::uint64_t worst_sample = 0;  ///< sample index of the max (the first if tied)
};

struct ControllerSummary {
  std::string controller;
  std::size_t samples = 0;
  std::size_t completed = 0;
  std::vector<std::uint64_t> failed_samples;
  /// share of all samples whose command ever exceeded u_sat (|u_cmd| > u_sat at some period)
  double exceeded_u_sat_share = 0.0;
  std::vector<MetricDistribution> metrics;
};

/// Requires rows of every sample 0 … N−1 (a whole study, or merged shards).
std::vector<ControllerSummary> summarize(const MonteCarloRows& rows);

/// montecarlo.json: header, θ box spanned by the samples, summaries, replay commands.
nlohmann::json montecarlo_json(const MonteCarloRows& rows,
                               const std::vector<ControllerSummary>& summary);
/// samples.csv: one row per (sample, controller): drawn parameters, θ, disturbance factors,
/// noise seed, metrics (numbers in round-trip form).
std::string samples_csv(const MonteCarloRows& rows);
/// The same text written row by row to `out` (what `hyservo montecarlo` and `merge` write).
void write_samples_csv(std::ostream& out, const MonteCarloRows& rows);
/// samples.csv's rows cell by cell (what write_samples_csv writes).
void sample_rows(const MonteCarloRows& rows, RowSink& sink);

/// {"index": I, "count": N} (in partial results and montecarlo.json).
nlohmann::json shard_json(const Shard& s);

/// A shard's partial result (everything needed to merge), and back. `source` names the file in
/// errors.
nlohmann::json partial_json(const MonteCarloRows& rows);
MonteCarloRows rows_from_partial(const nlohmann::json& j, const std::string& source);
/// partial_json(rows).dump() written draw by draw and run by run to `out` (what `hyservo
/// montecarlo --shard` writes): a large shard's JSON is never held in memory whole.
void write_partial_json(std::ostream& out, const MonteCarloRows& rows);
/// rows_from_partial(nlohmann::json::parse(text), source) with each draw and run converted as it
/// is parsed instead of kept as JSON (what `hyservo merge` reads with): the same rows, checks
/// and messages (tests/fuzz/fuzz_partial.cpp holds it to that); nlohmann::json::parse_error when
/// the text is not JSON, std::invalid_argument naming `source` for JSON that is not a partial
/// (a number beyond a double included).
MonteCarloRows read_partial(std::string_view text, const std::string& source);
/// The same from a stream, read as it is parsed: a partial's text is never held whole.
MonteCarloRows read_partial(std::istream& in, const std::string& source);
/// read_partial() of a file, streamed (what `hyservo merge` does): std::invalid_argument naming
/// the file when it is a folder, cannot be opened or goes on past `limit` bytes (a device, a
/// pipe without end), nlohmann::json::parse_error when it is not JSON.
MonteCarloRows read_partial_file(const std::filesystem::path& path,
                                 std::uintmax_t limit = std::uintmax_t{1} << 32);
/// Combines partials of one study into the rows one whole run gives. Throws std::invalid_argument
/// when they belong to different studies, overlap or leave samples out (naming which).
MonteCarloRows merge_partials(const std::vector<MonteCarloRows>& parts,
                              const std::vector<std::string>& sources);
/// The same, with the rows moved out of `parts` and each part released once its rows are moved
/// (`parts` is empty when it returns, untouched when it throws): what `hyservo merge` calls, so
/// that it holds about one part more than the study's rows rather than two copies of them.
MonteCarloRows merge_partials(std::vector<MonteCarloRows>&& parts,
                              const std::vector<std::string>& sources);
/// Re-derives every draw of `rows` from (scenario, the study's seed, the sample's index) and
/// compares it with the recorded one, bit for bit. Throws std::invalid_argument when the
/// scenario is not the study's (digest) or a draw differs (naming the sample and the field);
/// `source` names the scenario file in the message.
void verify_draws(const MonteCarloRows& rows, const Scenario& scenario, const std::string& source);

}  // namespace hyservo
