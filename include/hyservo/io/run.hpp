// A scenario run into its artifacts: what `hyservo run` does, as one library call. Every
// controller of the scenario (or the ones asked for) runs on the scenario's true plant; each run's
// samples stream to DIR/<controller>.csv as they are produced (bounded memory whatever the
// horizon), and DIR/summary.json gets the metrics, the parameters as run and the verdict on each
// of the paper's claims. Files appear under their names only when whole (written beside, then
// renamed).
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "hyservo/control/bound.hpp"
#include "hyservo/engine/simulator.hpp"
#include "hyservo/scenario/scenario.hpp"
#include "hyservo/theory/claims.hpp"

namespace hyservo {

/// The time-series files of a run: CSV (streamed), MATLAB .mat (mat_output.hpp), or both.
enum class SeriesFormat { csv, mat, both };
/// "csv", "mat", "both"; nullopt for anything else.
std::optional<SeriesFormat> series_format(std::string_view name) noexcept;

struct RunSettings {
  std::vector<std::string> controllers;  ///< empty: every controller the scenario defines
  bool series = true;                    ///< write DIR/<controller>.csv (and/or .mat)
  int record_every = 1;                  ///< keep every n-th period in the series
  SeriesFormat format = SeriesFormat::csv;
};

struct ScenarioRun {
  std::vector<SimulationResult> results;  ///< in the order run
  std::vector<ClaimVerdict> claims;
  /// SRISE's bound (13) when the scenario defines SRISE and the bound exceeds u_sat (a warning)
  std::optional<FeedforwardBound> failed_bound13;
  bool all_completed() const noexcept;
};

/// Runs and writes DIR/<controller>.csv and/or .mat (if series; the .mat with the controller's
/// summary.json entry as the struct `summary`) and DIR/summary.json; DIR must exist.
/// Throws ScenarioError for a controller the scenario does not define (before anything runs),
/// std::invalid_argument for settings out of range or values that make a run non-finite in its
/// first period (SimulationResult::not_finite_from_start), std::runtime_error for a write error.
ScenarioRun run_scenario(const Scenario& s, const RunSettings& settings,
                         const std::filesystem::path& dir);

/// The metrics table people compare: one row per controller of each summary.json (errors in mm),
/// the columns and their scale from kMetrics.
std::string metrics_table(const std::vector<nlohmann::json>& summaries);

}  // namespace hyservo
