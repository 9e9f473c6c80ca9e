// Results on disk: one CSV per controller run and one summary.json per scenario run. Every file
// is written to a temporary file in the same folder and renamed into place, so a reader never
// sees a half-written file under its final name.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "hyservo/claims.hpp"
#include "hyservo/scenario.hpp"
#include "hyservo/simulator.hpp"

namespace hyservo {

/// CSV with a header row of the signal names (SI units in the names, first column `time_s`)
/// and one row per stored sample; numbers in shortest round-trip form.
void write_csv(const std::filesystem::path& path, const TimeSeries& series);
std::string to_csv(const TimeSeries& series);

/// The summary of a scenario run: scenario name and source, parameters as run (true, nominal,
/// θ of each), the valve sizing and gain scale if any, the simulation settings, and under
/// `controllers.<name>` the gains and metrics of each run.
/// `claims`, when given, go under `claims` as {number, claim, criterion, verdict, evidence}.
nlohmann::json summary_json(const Scenario& scenario, const std::vector<SimulationResult>& runs,
                            const std::vector<ClaimVerdict>& claims = {});
void write_summary(const std::filesystem::path& path, const Scenario& scenario,
                   const std::vector<SimulationResult>& runs,
                   const std::vector<ClaimVerdict>& claims = {});

/// Writes `contents` to `path` atomically (temporary file in the same folder, then rename).
void write_file_atomically(const std::filesystem::path& path, const std::string& contents);

}  // namespace hyservo
