// Numeric CSV files with a header row: what a `file` reference or force reads, and the measured
// logs of `hyservo identify`. Numbers are read in the C locale; '#' lines and blank lines are
// skipped; the file is read with a cap on its size (read_input_file).
#pragma once

#include <cstddef>
#include <filesystem>
#include <string>
#include <vector>

namespace hyservo {

/// A CSV file's numeric columns by header name.
struct DataColumns {
  std::string path;
  std::vector<std::string> names;
  std::vector<std::vector<double>> values;  ///< values[j] is column names[j], row by row
  /// The column named `name`, or nullptr.
  const std::vector<double>* find(const std::string& name) const;
};

/// The largest data file read (256 MiB).
inline constexpr std::size_t kMaxDataFileBytes = std::size_t{256} << 20;

/// Reads `path`: a header of column names, then rows of finite numbers, one per column, two rows
/// or more. Throws std::invalid_argument "PATH[:LINE]: what is wrong" ("…:7: u_V = 'x': expected a
/// finite number", "…: expected a header and two rows or more").
DataColumns read_data_columns(const std::filesystem::path& path);

/// The step Δ of a time column with t_i = t_0 + i Δ for every row (within 1e-6 Δ). Throws
/// std::invalid_argument naming the first interval unlike the first one ("time_s = 0.5006 at
/// row 2503: the samples must be uniformly spaced (a step of 0.0004 s after 2501 steps of 0.0002
/// s)": a dropped sample), else the first row off the mean step ("… (expected 0.0006 s for a step
/// of 0.0002 s)"), or "time_s must increase".
double uniform_step(const std::vector<double>& t);

}  // namespace hyservo
