// MATLAB .mat output (MAT-file version 5, through libmatio): one file per controller run, one
// N×1 double variable per recorded signal under the CSV column's name, and the run's summary as
// a struct `summary`. MATLAB, Octave and scipy.io.loadmat read it:
//
//   r = load('results/consistent-case1/srise.mat');
//   plot(r.time_s, r.z1_m * 1e3); xlabel('t [s]'); ylabel('z_1 [mm]');
//   r.summary.max_abs_error_m
#pragma once

#include <cstddef>
#include <filesystem>
#include <span>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "hyservo/engine/simulator.hpp"

namespace hyservo {

/// Keeps a run's samples in memory, column by column, for write_mat_file (a .mat variable is
/// written whole). Refuses, with a message suggesting --every, to hold more than
/// kMatMaxValues values (8 B each).
class MatSeriesBuffer final : public SeriesSink {
 public:
  static constexpr std::size_t kMatMaxValues = std::size_t{1} << 27;  // 1 GiB of doubles
  void begin(const std::vector<std::string>& names) override;
  void row(std::span<const double> values) override;
  void end(bool completed) override;
  const std::vector<std::string>& names() const noexcept { return names_; }
  const std::vector<std::vector<double>>& columns() const noexcept { return columns_; }

 private:
  std::vector<std::string> names_;
  std::vector<std::vector<double>> columns_;
  std::size_t values_ = 0;
};

/// Passes every sample to two sinks (CSV and .mat together).
class TeeSink final : public SeriesSink {
 public:
  TeeSink(SeriesSink& a, SeriesSink& b) : a_(a), b_(b) {}
  void begin(const std::vector<std::string>& names) override;
  void row(std::span<const double> values) override;
  void end(bool completed) override;

 private:
  SeriesSink& a_;
  SeriesSink& b_;
};

/// Writes `path` (through a temporary file in the same folder, renamed into place): one N×1
/// double per column of `series`, named as the column, and `summary` (a JSON object) as the
/// struct `summary`: numbers as doubles, booleans as logicals, strings as char rows, arrays of
/// numbers as column vectors, objects as nested structs, null as []. Throws std::runtime_error
/// naming the file on a write error, std::invalid_argument for a name MATLAB cannot take.
void write_mat_file(const std::filesystem::path& path, const MatSeriesBuffer& series,
                    const nlohmann::json& summary);

/// Whether `name` is a valid MATLAB variable or field name (a letter, then letters, digits,
/// underscores; at most 63 characters).
bool valid_matlab_name(const std::string& name) noexcept;

}  // namespace hyservo
