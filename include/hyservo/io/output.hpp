// Results on disk: one CSV per controller run and one summary.json per scenario run. Every file
// is written to a temporary file in the same folder and renamed into place, so a reader never
// sees a half-written file under its final name.
#pragma once

#include <cstdio>
#include <filesystem>
#include <functional>
#include <ostream>
#include <span>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "hyservo/engine/simulator.hpp"
#include "hyservo/scenario/scenario.hpp"
#include "hyservo/theory/claims.hpp"
#include "hyservo/theory/theory.hpp"

namespace hyservo {

/// Appends `v` in the shortest form that reads back to the same double (every CSV of the tool).
void append_number(std::string& out, double v);

/// CSV with a header row of the signal names (SI units in the names, first column `time_s`)
/// and one row per stored sample; numbers in shortest round-trip form.
void write_csv(const std::filesystem::path& path, const TimeSeries& series);
std::string to_csv(const TimeSeries& series);

/// The summary of a scenario run: scenario name and source, parameters as run (true, nominal,
/// θ of each), the valve sizing and gain scale if any, the simulation settings, and under
/// `controllers.<name>` the gains and metrics of each run.
/// `claims`, when given, go under `claims` as {number, claim, criterion, verdict, evidence}.
/// One run's entry under summary.json's `controllers`: gains as run, the controller's own facts,
/// substeps, completion and metrics.
nlohmann::json controller_summary_json(const Scenario& scenario, const SimulationResult& run);
/// How a run's series files were recorded (summary.json's `series`).
struct SeriesRecord {
  int every = 1;          ///< every n-th controller period, and the last
  std::string chosen;     ///< how n was chosen
  double period_s = 0.0;  ///< T_s
};
nlohmann::json summary_json(const Scenario& scenario, const std::vector<SimulationResult>& runs,
                            const std::vector<ClaimVerdict>& claims = {},
                            const SeriesRecord* series = nullptr);
void write_summary(const std::filesystem::path& path, const Scenario& scenario,
                   const std::vector<SimulationResult>& runs,
                   const std::vector<ClaimVerdict>& claims = {},
                   const SeriesRecord* series = nullptr);

/// Streams a run's samples to a CSV file as they come (bounded memory for any horizon): rows go
/// to a temporary file in the same folder, which end() renames to `path`. Destroyed without
/// end() (an exception, a crash), it removes the temporary file: a file under `path` is always
/// a whole run (completed or stopped by a fault, as summary.json says). A write error (a full
/// disk) throws std::runtime_error naming the file.
class CsvFileSink final : public SeriesSink {
 public:
  explicit CsvFileSink(std::filesystem::path path);
  ~CsvFileSink() override;
  CsvFileSink(const CsvFileSink&) = delete;
  CsvFileSink& operator=(const CsvFileSink&) = delete;
  void begin(const std::vector<std::string>& names) override;
  void row(std::span<const double> values) override;
  void end(bool completed) override;
  std::size_t rows_written() const noexcept { return rows_; }

 private:
  void flush();
  std::filesystem::path path_, tmp_;
  std::FILE* file_ = nullptr;
  std::string buffer_;
  std::size_t rows_ = 0;
};

/// Every field of `s` by its table, {name: value}: integers as integers, booleans as booleans, a
/// choice as its text.
template <class S, std::size_t N>
nlohmann::json fields_json(const S& s, const Field<S> (&table)[N]) {
  nlohmann::json j = nlohmann::json::object();
  for (const Field<S>& f : table) {
    nlohmann::json& v = j[std::string(f.info.name)];
    std::visit(
        [&](auto m) {
          if constexpr (std::is_same_v<decltype(m), FieldAccess<S>>) {
            v = std::string(f.info.choices[static_cast<std::size_t>(m.get(s))]);
          } else {
            v = s.*m;
          }
        },
        f.member);
  }
  return j;
}

/// The JSON forms used in every result file (numbers round-trip exactly), and back.
nlohmann::json plant_json(const PlantParameters& p);
nlohmann::json theta_json(const Theta& t);
nlohmann::json metrics_json(const Metrics& m);
/// Every metric's name, unit, label, description and display scale (summary.json's `schema`).
nlohmann::json metrics_schema();
/// Label, colour, line style and listing order of the named registered controllers (the
/// `schema.controllers` block of summary.json and montecarlo.json).
nlohmann::json controller_styles(const std::vector<std::string>& names);
PlantParameters plant_from_json(const nlohmann::json& j);
Metrics metrics_from_json(const nlohmann::json& j);

/// What `hyservo check --json` prints: every field of a TheoryReport, SI units in the names.
nlohmann::json theory_json(const TheoryReport& report);
/// A loop's margins; a margin that does not exist (+∞) and its frequency are null.
nlohmann::json margins_json(const LoopMargins& m);

/// A fresh temporary name beside `path` to write it under and then rename: ".NAME.N.tmpPID",
/// N counted per process, so that no two writers of one file — threads or processes — share a
/// temporary, and a killed process's leftover is known by its PID (ResultsFolder removes it).
std::filesystem::path temporary_beside(const std::filesystem::path& path);

/// Writes `contents` to `path` atomically (temporary file in the same folder, then rename).
void write_file_atomically(const std::filesystem::path& path, const std::string& contents);
/// The same for contents written piece by piece by `write` into the temporary file (a large file
/// is then never held in memory whole); the file appears only if everything was written.
void write_stream_atomically(const std::filesystem::path& path,
                             const std::function<void(std::ostream&)>& write);
/// The same for a file that must not exist: moved into place only if nothing is at `path` by
/// then, in one step (a second writer or a file made meanwhile is never replaced); otherwise
/// std::runtime_error "PATH: exists (made while this wrote)", the temporary removed.
void write_new_file(const std::filesystem::path& path,
                    const std::function<void(std::ostream&)>& write);

}  // namespace hyservo
